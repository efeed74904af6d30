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
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include <Eigen/Core>

#include "engine/core/shared_math.h"

namespace vircam {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// 360-degree equirectangular (the 360Loc c0 camera). No parameters beyond the image size.
struct EquirectModel {
  static constexpr int kId = CAM_EQUIRECT;
  static constexpr std::string_view kName = "equirect";
  bool operator==(const EquirectModel&) const = default;
};

struct PinholeModel {
  static constexpr int kId = CAM_PINHOLE;
  static constexpr std::string_view kName = "pinhole";
  double fx = 0, fy = 0, cx = 0, cy = 0;
  bool operator==(const PinholeModel&) const = default;
};

// Double Sphere (Usenko, Demmel, Cremers 2018): xi in [-1, 1], alpha in [0, 1].
struct DoubleSphereModel {
  static constexpr int kId = CAM_DOUBLE_SPHERE;
  static constexpr std::string_view kName = "double_sphere";
  double fx = 0, fy = 0, cx = 0, cy = 0, xi = 0, alpha = 0;
  bool operator==(const DoubleSphereModel&) const = default;
};

// Kannala-Brandt with 4 radial terms (OpenCV fisheye's parameters, but theta = atan2(r, z) so it
// stays valid past 90 degrees).
struct KannalaBrandtModel {
  static constexpr int kId = CAM_KANNALA_BRANDT;
  static constexpr std::string_view kName = "kannala_brandt";
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 4> k{};
  bool operator==(const KannalaBrandtModel&) const = default;
};

// Unified camera model in basalt's form: alpha in [0, 1] (Mei's xi = alpha / (1 - alpha)).
struct UnifiedModel {
  static constexpr int kId = CAM_UNIFIED;
  static constexpr std::string_view kName = "unified";
  double fx = 0, fy = 0, cx = 0, cy = 0, alpha = 0;
  bool operator==(const UnifiedModel&) const = default;
};

// Extended Unified (Khomenko et al. 2016): alpha in [0, 1], beta > 0.
struct ExtUnifiedModel {
  static constexpr int kId = CAM_EXT_UNIFIED;
  static constexpr std::string_view kName = "extended_unified";
  double fx = 0, fy = 0, cx = 0, cy = 0, alpha = 0, beta = 1;
  bool operator==(const ExtUnifiedModel&) const = default;
};

// OpenCV's pinhole with radial-tangential distortion; the coefficients in cv::calibrateCamera's
// distCoeffs order (k1, k2, p1, p2, k3). Valid inside the disc where the distortion stays
// invertible (camera_math.h), so unlike cv::undistortPoints it says where it fails. OpenCV puts
// (0,0) at the centre of the top-left pixel: its calibration's cx, cy are ours minus 0.5.
struct RadTanModel {
  static constexpr int kId = CAM_RADTAN;
  static constexpr std::string_view kName = "pinhole_radtan";
  double fx = 0, fy = 0, cx = 0, cy = 0, k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool operator==(const RadTanModel&) const = default;
};

// FOV model (Devernay & Faugeras 2001): w in (0, pi) radians; continued past 90 degrees with
// atan2, so every ray but -z is valid.
struct FovModel {
  static constexpr int kId = CAM_FOV;
  static constexpr std::string_view kName = "fov";
  double fx = 0, fy = 0, cx = 0, cy = 0, w = 0;
  bool operator==(const FovModel&) const = default;
};

// A cube map: six 90-degree pinhole faces of s x s pixels in one image, in FFmpeg v360's order
// r l u d f b (+x, -x, -y, +y, +z, -z); the layout follows from the image size: horizon 6 x 1
// faces (W = 6 s, H = s) or dice 4 x 3 (W = 4 s, H = 3 s; u above f, then l f r b, d below f).
// Face orientations: shaders/shared/camera_math.h (cube_project); docs/cameras.md.
enum class CubeLayout { Horizon = 0, Dice = 1 };
struct CubeModel {
  static constexpr int kId = CAM_CUBE;
  static constexpr std::string_view kName = "cube";
  CubeLayout layout = CubeLayout::Horizon;
  bool operator==(const CubeModel&) const = default;
};
// The cube layout an image size has, or nullopt (not 6:1 or 4:3 with square faces).
std::optional<CubeLayout> CubeLayoutOf(int width, int height);
// Face f (0..5, order r l u d f b)'s tile in the layout: (column, row) in faces.
std::pair<int, int> CubeFaceTile(CubeLayout layout, int face);
// "r", "l", "u", "d", "f", "b" (FFmpeg v360's letters: right, left, up, down, front, back).
std::string_view CubeFaceName(int face);

// The list of models, written once; std::visit expands it wherever code switches on a model.
using CameraModel = std::variant<EquirectModel, PinholeModel, DoubleSphereModel, KannalaBrandtModel,
                                 UnifiedModel, ExtUnifiedModel, RadTanModel, FovModel, CubeModel>;

// The model names, in variant order ("equirect", "pinhole", ...).
std::array<std::string_view, std::variant_size_v<CameraModel>> CameraModelNames();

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

// Describe(), for logs and test failure messages.
std::ostream& operator<<(std::ostream& os, const Camera& camera);

// What is wrong with these parameters, or "" if nothing (used by Camera's constructor).
std::string CheckCamera(int width, int height, const CameraModel& model, std::optional<double> fov_deg);

}  // namespace vircam
