#pragma once
// Camera models as small value types. The formulas, the valid domains and the conventions are
// written once, in shaders/shared/camera_math.h (shared with the GPU kernels); read its header.
//
//   camera frame: x right, y down, z forward;  pixels: (0,0) is the top-left corner of the image,
//   pixel (i, j) is centred at (i + 0.5, j + 0.5);  rays: unit vectors.
//
// A Camera is an image size, one model's parameters (a std::variant of the structs below), and an
// optional fov limit (degrees) that masks rays farther than fov/2 from +z, as a real lens's image
// circle does. Cameras are validated on construction: impossible parameters (a negative focal
// length, Double Sphere alpha outside [0, 1], ...) throw std::invalid_argument saying which and
// why. project / unproject never throw: they return std::nullopt outside the model's domain.
#include <array>
#include <functional>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "engine/core/shared_math.h"

namespace vircam {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// ---- the models: one struct each, listed once in shaders/shared/camera_models.h ----
// A model struct has its parameters as fields (a default-constructed one has the defaults) and:
//   kKeys                    the camera-file keys of those parameters, in file order;
//   Fields(m)                the same parameters as fields of m, in that order (std::tie);
//   Check(width, height)     what is wrong with the parameters for that image, or "";
//   SetParams(p, w, h)       its slots of the GPU parameter block (k0..k3, as camera_math.h's
//                            comment lays them out) and the derived ones (w1, theta_max, r_max);
// and may have
//   Describe(os, w, h)       its part of Camera::Describe (default: " key=value" per key);
//   FitSize(w, h)            what follows from the image size (a cube's layout) when the model is
//                            read from keys;
//   kSizeNote                said after "imgw, imgh" where a message lists the keys it needs.
// Everything else (the variant, names, reading and writing files, Describe, CameraFromKeys, the
// kernels' dispatch) comes from the registry and these members.

// 360-degree equirectangular (the 360Loc c0 camera). No parameters beyond the image size.
struct EquirectModel {
  static constexpr std::array<const char*, 0> kKeys{};
  template <class M> static auto Fields(M&) { return std::tie(); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  bool operator==(const EquirectModel&) const = default;
};

struct PinholeModel {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  static constexpr std::array kKeys{"fx", "fy", "cx", "cy"};
  template <class M> static auto Fields(M& m) { return std::tie(m.fx, m.fy, m.cx, m.cy); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  bool operator==(const PinholeModel&) const = default;
};

// Double Sphere (Usenko, Demmel, Cremers 2018): xi in [-1, 1], alpha in [0, 1].
struct DoubleSphereModel {
  double fx = 0, fy = 0, cx = 0, cy = 0, xi = 0, alpha = 0;
  static constexpr std::array kKeys{"fx", "fy", "cx", "cy", "xi", "alpha"};
  template <class M> static auto Fields(M& m) { return std::tie(m.fx, m.fy, m.cx, m.cy, m.xi, m.alpha); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  bool operator==(const DoubleSphereModel&) const = default;
};

// Kannala-Brandt with 4 radial terms (OpenCV fisheye's parameters, but theta = atan2(r, z) so it
// stays valid past 90 degrees).
struct KannalaBrandtModel {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 4> k{};
  static constexpr std::array kKeys{"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"};
  template <class M> static auto Fields(M& m) { return std::tie(m.fx, m.fy, m.cx, m.cy, m.k[0], m.k[1], m.k[2], m.k[3]); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  void Describe(std::ostream& os, int width, int height) const;  // "k=k1,k2,k3,k4"
  bool operator==(const KannalaBrandtModel&) const = default;
};

// Unified camera model in basalt's form: alpha in [0, 1] (Mei's xi = alpha / (1 - alpha)).
struct UnifiedModel {
  double fx = 0, fy = 0, cx = 0, cy = 0, alpha = 0;
  static constexpr std::array kKeys{"fx", "fy", "cx", "cy", "alpha"};
  template <class M> static auto Fields(M& m) { return std::tie(m.fx, m.fy, m.cx, m.cy, m.alpha); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  bool operator==(const UnifiedModel&) const = default;
};

// Extended Unified (Khomenko et al. 2016): alpha in [0, 1], beta > 0.
struct ExtUnifiedModel {
  double fx = 0, fy = 0, cx = 0, cy = 0, alpha = 0, beta = 1;
  static constexpr std::array kKeys{"fx", "fy", "cx", "cy", "alpha", "beta"};
  template <class M> static auto Fields(M& m) { return std::tie(m.fx, m.fy, m.cx, m.cy, m.alpha, m.beta); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  bool operator==(const ExtUnifiedModel&) const = default;
};

// OpenCV's pinhole with radial-tangential distortion; the coefficients in cv::calibrateCamera's
// distCoeffs order (k1, k2, p1, p2, k3). Valid inside the disc where the distortion stays
// invertible (camera_math.h), so unlike cv::undistortPoints it says where it fails. OpenCV puts
// (0,0) at the centre of the top-left pixel: its calibration's cx, cy are ours minus 0.5.
struct RadTanModel {
  double fx = 0, fy = 0, cx = 0, cy = 0, k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  static constexpr std::array kKeys{"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  template <class M> static auto Fields(M& m) { return std::tie(m.fx, m.fy, m.cx, m.cy, m.k1, m.k2, m.p1, m.p2, m.k3); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  bool operator==(const RadTanModel&) const = default;
};

// FOV model (Devernay & Faugeras 2001): w in (0, pi) radians; continued past 90 degrees with
// atan2, so every ray but -z is valid.
struct FovModel {
  double fx = 0, fy = 0, cx = 0, cy = 0, w = 0;
  static constexpr std::array kKeys{"fx", "fy", "cx", "cy", "w"};
  template <class M> static auto Fields(M& m) { return std::tie(m.fx, m.fy, m.cx, m.cy, m.w); }
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  bool operator==(const FovModel&) const = default;
};

// A cube map: six 90-degree pinhole faces of s x s pixels in one image, in FFmpeg v360's order
// r l u d f b (+x, -x, -y, +y, +z, -z); the layout follows from the image size: horizon 6 x 1
// faces (W = 6 s, H = s) or dice 4 x 3 (W = 4 s, H = 3 s; u above f, then l f r b, d below f).
// Face orientations: shaders/shared/camera_math.h (cube_project); docs/cameras.md.
enum class CubeLayout { Horizon = 0, Dice = 1 };
struct CubeModel {
  CubeLayout layout = CubeLayout::Horizon;
  static constexpr std::array<const char*, 0> kKeys{};  // the layout follows from imgw x imgh
  static constexpr std::string_view kSizeNote = " (6:1 horizon or 4:3 dice faces)";
  template <class M> static auto Fields(M&) { return std::tie(); }
  void FitSize(int width, int height);
  std::string Check(int width, int height) const;
  void SetParams(shared::f64::CameraParams& p, int width, int height) const;
  void Describe(std::ostream& os, int width, int height) const;  // "horizon faces 16px"
  bool operator==(const CubeModel&) const = default;
};
// The cube layout an image size has, or nullopt (not 6:1 or 4:3 with square faces).
std::optional<CubeLayout> CubeLayoutOf(int width, int height);
// Face f (0..5, order r l u d f b)'s tile in the layout: (column, row) in faces.
std::pair<int, int> CubeFaceTile(CubeLayout layout, int face);
// "r", "l", "u", "d", "f", "b" (FFmpeg v360's letters: right, left, up, down, front, back).
std::string_view CubeFaceName(int face);

// ---- what the registry makes of them ----

namespace camera_detail {
template <class Ignored, class... Ts> struct VariantOf { using type = std::variant<Ts...>; };
template <class M> struct Registry;  // kId, kName of each model struct
#define VC_CAM_REGISTRY_(A, ID, N, NAME, PREFIX, TYPE)    \
  template <> struct Registry<TYPE> {                     \
    static constexpr int kId = N;                         \
    static constexpr std::string_view kName = #NAME;       \
  };
VC_CAMERA_MODELS(VC_CAM_REGISTRY_, _)
#undef VC_CAM_REGISTRY_
#define VC_CAM_TYPE_(A, ID, N, NAME, PREFIX, TYPE) , TYPE
}  // namespace camera_detail

// The list of models, in registry order; std::visit expands it wherever code switches on a model.
using CameraModel = camera_detail::VariantOf<void VC_CAMERA_MODELS(VC_CAM_TYPE_, _)>::type;
#undef VC_CAM_TYPE_

// A model struct's id (CAM_<ID>, CameraParams::model) and name ("double_sphere").
template <class M> inline constexpr int kCameraModelId = camera_detail::Registry<M>::kId;
template <class M> inline constexpr std::string_view kCameraModelName = camera_detail::Registry<M>::kName;

// The model names, in registry order ("equirect", "pinhole", ...).
std::array<std::string_view, std::variant_size_v<CameraModel>> CameraModelNames();
// A default-constructed model of that name, or nullopt.
std::optional<CameraModel> CameraModelNamed(std::string_view name);
// The model's parameter keys (its kKeys), in file order.
std::vector<std::string_view> CameraModelKeys(const CameraModel& model);
// "imgw, imgh, fx, fy, cx, cy, xi, alpha": every key a camera of this model needs.
std::string CameraModelNeeds(const CameraModel& model);
// The model's parameters with their keys, in file order.
std::vector<std::pair<std::string_view, double>> CameraModelValues(const CameraModel& model);

class Camera {
 public:
  // Throws std::invalid_argument if the size, the parameters or the fov are impossible.
  Camera(int width, int height, CameraModel model, std::optional<double> fov_deg = std::nullopt);

  static Camera Equirect(int width, int height) { return Camera(width, height, EquirectModel{}); }

  int width() const { return width_; }
  int height() const { return height_; }
  const CameraModel& model() const { return model_; }
  std::string_view model_name() const;
  int model_id() const { return params_.model; }
  bool is_equirect() const { return std::holds_alternative<EquirectModel>(model_); }
  std::optional<double> fov_limit_deg() const { return fov_deg_; }

  // Ray (any length, camera frame) -> pixel. nullopt outside the model's (and fov limit's) domain;
  // the pixel may still lie outside the image (see in_image).
  std::optional<Vec2> project(const Vec3& p_in_cam) const;
  // Pixel -> unit ray. nullopt where the pixel sees nothing (outside a fisheye's circle, ...).
  std::optional<Vec3> unproject(const Vec2& px) const;

  // project and unproject choose the model per call. A loop over pixels chooses it once per image
  // instead: VisitMath(f) calls f(math) once, where math.project / math.unproject are this
  // camera's, with the same results, compiled for its model (so f's body is compiled once per
  // model, the model's math inlined).
  template <class F> decltype(auto) VisitMath(F&& f) const;
  bool in_image(const Vec2& px) const { return shared::f64::cam_in_image(params_, {px.x(), px.y()}); }

  // Twice the largest angle from +z over the image's valid pixels (sampled densely along the
  // border and the centre lines), in degrees; 360 for an equirect.
  double field_of_view_deg() const;

  // Parameters in the layout of shaders/shared/camera_math.h: double for CPU code, float for GPU.
  const shared::f64::CameraParams& params() const { return params_; }
  shared::f32::CameraParams gpu_params() const;

  // One line, for logs and messages: "double_sphere 1280x1024 fx=... fov=195".
  std::string Describe() const;

  bool operator==(const Camera& o) const {
    return width_ == o.width_ && height_ == o.height_ && model_ == o.model_ && fov_deg_ == o.fov_deg_;
  }

 private:
  int width_;
  int height_;
  CameraModel model_;
  std::optional<double> fov_deg_;
  shared::f64::CameraParams params_;
};

// The math of one model over a camera's parameters (Camera::VisitMath).
template <class Model> struct CameraMath {
  const shared::f64::CameraParams& params;
  std::optional<Vec2> project(const Vec3& p) const {
    shared::f64::real2 px;
    if (!Model::project(params, {p.x(), p.y(), p.z()}, px)) return std::nullopt;
    return Vec2(px.x, px.y);
  }
  std::optional<Vec3> unproject(const Vec2& px) const {
    shared::f64::real3 r;
    if (!Model::unproject(params, {px.x(), px.y()}, r)) return std::nullopt;
    return Vec3(r.x, r.y, r.z);
  }
};

template <class F> decltype(auto) Camera::VisitMath(F&& f) const {
  return shared::f64::cam_visit(params_.model, [&](auto model) { return f(CameraMath<decltype(model)>{params_}); });
}

// Describe(), for logs and test failure messages.
std::ostream& operator<<(std::ostream& os, const Camera& camera);

// What is wrong with these parameters, or "" if nothing (used by Camera's constructor).
std::string CheckCamera(int width, int height, const CameraModel& model, std::optional<double> fov_deg);

// The model named `name` for a width x height image, its parameters need(key) for each of its keys,
// in file order (need throws for a key it does not have). Throws std::invalid_argument for an
// unknown name. The camera-file reader and CameraFromKeys build models with it.
CameraModel CameraModelFromKeys(std::string_view name, int width, int height,
                                const std::function<double(std::string_view key)>& need);

// A camera from a model name, an image size and the model's parameters by their camera-file keys
// (docs/cameras.md; imgw, imgh and fov are the other arguments), e.g. for Python's
// Camera.from_params. Throws std::invalid_argument, saying which, for an unknown model, a key the
// model does not have, a missing key or an impossible parameter (as Camera's constructor).
// CameraModelValues(camera.model()) is its inverse.
Camera CameraFromKeys(std::string_view model, int width, int height, const std::map<std::string, double, std::less<>>& keys,
                      std::optional<double> fov_deg = std::nullopt);

}  // namespace vircam
