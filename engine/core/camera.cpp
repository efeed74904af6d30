#include "engine/core/camera.h"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace vircam {
namespace {

bool Finite(double v) { return std::isfinite(v); }

std::string KnownModels() {
  std::string s;
  for (std::string_view n : CameraModelNames()) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

std::string CheckFocal(double fx, double fy, double cx, double cy) {
  if (!Finite(fx) || !Finite(fy) || fx <= 0 || fy <= 0)
    return "focal length must be positive (fx=" + std::to_string(fx) + ", fy=" + std::to_string(fy) + ")";
  if (!Finite(cx) || !Finite(cy)) return "principal point must be finite";
  return "";
}

std::string CheckAlpha(double alpha) {
  if (!Finite(alpha) || alpha < 0 || alpha > 1)
    return "alpha must be in [0, 1] (alpha=" + std::to_string(alpha) + ")";
  return "";
}

// Unified-projection bound of camera_math.h: w1 and the unprojection radius (sqrt of the r2 bound).
void UnifiedBounds(double alpha, double beta, shared::f64::CameraParams& p) {
  p.w1 = alpha <= 0.5 ? alpha / (1 - alpha) : (1 - alpha) / alpha;
  p.r_max = alpha > 0.5 ? std::sqrt(1.0 / (beta * (2 * alpha - 1))) : 1e30;
}

// First angle in (0, pi] where Kannala-Brandt's d(theta) stops increasing, or pi.
double KbThetaMax(const shared::f64::CameraParams& p) {
  const double step = 1e-3;
  double prev = 0;
  for (double t = step; t <= M_PI + 1e-12; t += step) {
    if (shared::f64::kb_dd(p, t) <= 0) {
      double lo = prev, hi = t;  // bisect the sign change of d'
      for (int i = 0; i < 60; ++i) {
        double mid = 0.5 * (lo + hi);
        (shared::f64::kb_dd(p, mid) > 0 ? lo : hi) = mid;
      }
      return lo;
    }
    prev = t;
  }
  return M_PI;
}

// Radtan's domain (camera_math.h): the smallest eigenvalue of the distortion's (symmetric)
// Jacobian at q, and d(r radial(r))/dr.
double RtMinEigen(const shared::f64::CameraParams& p, double qx, double qy) {
  shared::f64::real3 j = shared::f64::rt_jacobian(p, {qx, qy});
  return 0.5 * (j.x + j.z) - std::hypot(0.5 * (j.x - j.z), j.y);
}

// The smaller of d(r radial)/dr and the smallest eigenvalue over the circle |q| = r (64
// directions, then golden-section search around the smallest; without p1, p2 the eigenvalue does
// not depend on the direction).
double RtMinStretch(const shared::f64::CameraParams& p, double r) {
  const int n = 64;
  auto at = [&](double phi) { return RtMinEigen(p, r * std::cos(phi), r * std::sin(phi)); };
  int best = 0;
  double best_v = at(0);
  for (int i = 1; i < n; ++i)
    if (double v = at(2 * M_PI * i / n); v < best_v) best_v = v, best = i;
  double a = 2 * M_PI * (best - 1) / n, b = 2 * M_PI * (best + 1) / n;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 40; ++i) {
    double c = b - g * (b - a), d = a + g * (b - a);
    if (at(c) < at(d)) b = d; else a = c;
  }
  const double r2 = r * r;
  const double radial_slope = shared::f64::rt_radial(p, r2) + 2 * r2 * shared::f64::rt_dradial(p, r2);
  return std::min({best_v, at(0.5 * (a + b)), radial_slope});
}

// r_max: the first radius where RtMinStretch falls to kRtMinStretch, capped at kRtRadiusCap.
constexpr double kRtMinStretch = 0.05;
constexpr double kRtRadiusCap = 10.0;
double RtRadiusMax(const shared::f64::CameraParams& p) {
  const int steps = 1000;  // 0.01 apart
  double prev = 0;
  for (int i = 1; i <= steps; ++i) {
    double r = kRtRadiusCap * i / steps;
    if (RtMinStretch(p, r) <= kRtMinStretch) {
      double lo = prev, hi = r;  // bisect the crossing
      for (int k = 0; k < 60; ++k) {
        double mid = 0.5 * (lo + hi);
        (RtMinStretch(p, mid) > kRtMinStretch ? lo : hi) = mid;
      }
      return lo;
    }
    prev = r;
  }
  return kRtRadiusCap;
}

// Applies f to each (key, field) of a model, in file order.
template <class M, class F> void ForEachKey(M& m, F&& f) {
  using Model = std::remove_const_t<M>;
  auto fields = Model::Fields(m);
  static_assert(std::tuple_size_v<decltype(fields)> == Model::kKeys.size(), "kKeys and Fields must agree");
  [&]<size_t... I>(std::index_sequence<I...>) { (f(std::string_view(Model::kKeys[I]), std::get<I>(fields)), ...); }(
      std::make_index_sequence<Model::kKeys.size()>());
}

shared::f64::CameraParams MakeParams(int width, int height, const CameraModel& model, std::optional<double> fov_deg) {
  shared::f64::CameraParams p{};
  p.width = width;
  p.height = height;
  p.cos_half_fov = fov_deg ? std::cos(*fov_deg * M_PI / 360.0) : -2.0;
  std::visit(
      [&](const auto& m) {
        p.model = kCameraModelId<std::decay_t<decltype(m)>>;
        m.SetParams(p, width, height);
      },
      model);
  return p;
}

void SetFocal(shared::f64::CameraParams& p, double fx, double fy, double cx, double cy) {
  p.fx = fx, p.fy = fy, p.cx = cx, p.cy = cy;
}

}  // namespace

// ---- the models' own parts (camera.h) ----

std::string EquirectModel::Check(int width, int height) const {
  return width == 2 * height ? "" : "an equirect image must be twice as wide as high (got " + std::to_string(width) +
                                        "x" + std::to_string(height) + ")";
}
void EquirectModel::SetParams(shared::f64::CameraParams& p, int width, int height) const {
  p.fx = width / (2 * M_PI);  // for reference only; the math uses width/height
  p.fy = height / M_PI;
  p.cx = width / 2.0;
  p.cy = height / 2.0;
}

std::string PinholeModel::Check(int, int) const { return CheckFocal(fx, fy, cx, cy); }
void PinholeModel::SetParams(shared::f64::CameraParams& p, int, int) const { SetFocal(p, fx, fy, cx, cy); }

std::string DoubleSphereModel::Check(int, int) const {
  std::string e = CheckFocal(fx, fy, cx, cy);
  if (e.empty() && (!Finite(xi) || xi < -1 || xi > 1)) e = "xi must be in [-1, 1] (xi=" + std::to_string(xi) + ")";
  return e.empty() ? CheckAlpha(alpha) : e;
}
void DoubleSphereModel::SetParams(shared::f64::CameraParams& p, int, int) const {
  SetFocal(p, fx, fy, cx, cy);
  p.k0 = xi, p.k1 = alpha;
  UnifiedBounds(alpha, 1.0, p);
}

std::string KannalaBrandtModel::Check(int, int) const {
  std::string e = CheckFocal(fx, fy, cx, cy);
  for (double v : k)
    if (e.empty() && !Finite(v)) e = "distortion coefficients k1..k4 must be finite";
  return e;
}
void KannalaBrandtModel::SetParams(shared::f64::CameraParams& p, int, int) const {
  SetFocal(p, fx, fy, cx, cy);
  p.k0 = k[0], p.k1 = k[1], p.k2 = k[2], p.k3 = k[3];
  p.theta_max = KbThetaMax(p);
  p.r_max = shared::f64::kb_d(p, p.theta_max);
}
void KannalaBrandtModel::Describe(std::ostream& s, int, int) const {
  s << " fx=" << fx << " fy=" << fy << " cx=" << cx << " cy=" << cy << " k=" << k[0] << ',' << k[1] << ',' << k[2]
    << ',' << k[3];
}

std::string UnifiedModel::Check(int, int) const {
  std::string e = CheckFocal(fx, fy, cx, cy);
  return e.empty() ? CheckAlpha(alpha) : e;
}
void UnifiedModel::SetParams(shared::f64::CameraParams& p, int, int) const {
  SetFocal(p, fx, fy, cx, cy);
  p.k0 = alpha, p.k1 = 1.0;
  UnifiedBounds(alpha, 1.0, p);
}

std::string ExtUnifiedModel::Check(int, int) const {
  std::string e = CheckFocal(fx, fy, cx, cy);
  if (e.empty()) e = CheckAlpha(alpha);
  if (e.empty() && (!Finite(beta) || beta <= 0)) e = "beta must be positive (beta=" + std::to_string(beta) + ")";
  return e;
}
void ExtUnifiedModel::SetParams(shared::f64::CameraParams& p, int, int) const {
  SetFocal(p, fx, fy, cx, cy);
  p.k0 = alpha, p.k1 = beta;
  UnifiedBounds(alpha, beta, p);
}

std::string RadTanModel::Check(int, int) const {
  std::string e = CheckFocal(fx, fy, cx, cy);
  for (double v : {k1, k2, p1, p2, k3})
    if (e.empty() && !Finite(v)) e = "distortion coefficients k1, k2, p1, p2, k3 must be finite";
  return e;
}
void RadTanModel::SetParams(shared::f64::CameraParams& p, int, int) const {
  SetFocal(p, fx, fy, cx, cy);
  p.k0 = k1, p.k1 = k2, p.k2 = p1, p.k3 = p2, p.theta_max = k3;
  p.r_max = RtRadiusMax(p);
}

std::string FovModel::Check(int, int) const {
  std::string e = CheckFocal(fx, fy, cx, cy);
  if (e.empty() && (!Finite(w) || w <= 0 || w >= M_PI)) e = "w must be in (0, pi) radians (w=" + std::to_string(w) + ")";
  return e;
}
void FovModel::SetParams(shared::f64::CameraParams& p, int, int) const {
  SetFocal(p, fx, fy, cx, cy);
  p.k0 = w;
  p.w1 = 2 * std::tan(w / 2);
  p.r_max = M_PI / w;
}

void CubeModel::FitSize(int width, int height) {
  layout = CubeLayoutOf(width, height).value_or(CubeLayout::Horizon);  // a bad size fails in Check
}
std::string CubeModel::Check(int width, int height) const {
  auto size_layout = CubeLayoutOf(width, height);
  if (!size_layout)
    return "a cube map image must be 6 x 1 (horizon) or 4 x 3 (dice) square faces (got " + std::to_string(width) + "x" +
           std::to_string(height) + ")";
  if (*size_layout != layout)
    return std::string("a ") + (layout == CubeLayout::Dice ? "dice" : "horizon") + " cube map must be " +
           (layout == CubeLayout::Dice ? "4 x 3" : "6 x 1") + " faces (got " + std::to_string(width) + "x" +
           std::to_string(height) + ")";
  return "";
}
void CubeModel::SetParams(shared::f64::CameraParams& p, int width, int height) const {
  p.k0 = layout == CubeLayout::Dice ? 1 : 0;
  const double face = layout == CubeLayout::Dice ? height / 3 : height;
  p.fx = p.fy = face / 2;  // each face's focal length, for reference only
  p.cx = width / 2.0;
  p.cy = height / 2.0;
}
void CubeModel::Describe(std::ostream& s, int, int height) const {
  s << (layout == CubeLayout::Dice ? " dice" : " horizon") << " faces " << (layout == CubeLayout::Dice ? height / 3 : height)
    << "px";
}

// ---- from the registry ----

std::optional<CubeLayout> CubeLayoutOf(int width, int height) {
  if (width > 0 && height > 0 && width == 6 * height) return CubeLayout::Horizon;
  if (width > 0 && height > 0 && height % 3 == 0 && width == 4 * (height / 3)) return CubeLayout::Dice;
  return std::nullopt;
}

std::pair<int, int> CubeFaceTile(CubeLayout layout, int face) {
  if (layout == CubeLayout::Horizon) return {face, 0};
  static constexpr std::pair<int, int> kDice[6] = {{2, 1}, {0, 1}, {1, 0}, {1, 2}, {1, 1}, {3, 1}};
  return kDice[std::clamp(face, 0, 5)];
}

std::string_view CubeFaceName(int face) {
  static constexpr std::string_view kNames[6] = {"r", "l", "u", "d", "f", "b"};
  return kNames[std::clamp(face, 0, 5)];
}

std::array<std::string_view, std::variant_size_v<CameraModel>> CameraModelNames() {
  std::array<std::string_view, std::variant_size_v<CameraModel>> names;
  [&]<size_t... I>(std::index_sequence<I...>) {
    ((names[I] = kCameraModelName<std::variant_alternative_t<I, CameraModel>>), ...);
  }(std::make_index_sequence<names.size()>());
  return names;
}

std::optional<CameraModel> CameraModelNamed(std::string_view name) {
  std::optional<CameraModel> model;
  [&]<size_t... I>(std::index_sequence<I...>) {
    ((name == kCameraModelName<std::variant_alternative_t<I, CameraModel>> ? void(model.emplace(std::in_place_index<I>))
                                                                           : void()),
     ...);
  }(std::make_index_sequence<std::variant_size_v<CameraModel>>());
  return model;
}

std::vector<std::string_view> CameraModelKeys(const CameraModel& model) {
  return std::visit(
      [](const auto& m) {
        using M = std::decay_t<decltype(m)>;
        return std::vector<std::string_view>(M::kKeys.begin(), M::kKeys.end());
      },
      model);
}

std::string CameraModelNeeds(const CameraModel& model) {
  std::string s = "imgw, imgh";
  for (std::string_view k : CameraModelKeys(model)) s += ", " + std::string(k);
  std::visit(
      [&](const auto& m) {
        if constexpr (requires { std::decay_t<decltype(m)>::kSizeNote; }) s += std::decay_t<decltype(m)>::kSizeNote;
      },
      model);
  return s;
}

std::vector<std::pair<std::string_view, double>> CameraModelValues(const CameraModel& model) {
  std::vector<std::pair<std::string_view, double>> kv;
  std::visit([&](const auto& m) { ForEachKey(m, [&](std::string_view key, double v) { kv.emplace_back(key, v); }); },
             model);
  return kv;
}

CameraModel CameraModelFromKeys(std::string_view name, int width, int height,
                                const std::function<double(std::string_view key)>& need) {
  std::optional<CameraModel> model = CameraModelNamed(name);
  if (!model) throw std::invalid_argument("unknown camera model '" + std::string(name) + "' (known: " + KnownModels() + ")");
  std::visit(
      [&](auto& m) {
        ForEachKey(m, [&](std::string_view key, double& v) { v = need(key); });
        if constexpr (requires { m.FitSize(width, height); }) m.FitSize(width, height);
      },
      *model);
  return *model;
}

Camera CameraFromKeys(std::string_view model, int width, int height, const std::map<std::string, double, std::less<>>& keys,
                      std::optional<double> fov_deg) {
  const std::optional<CameraModel> named = CameraModelNamed(model);
  if (!named) throw std::invalid_argument("unknown camera model '" + std::string(model) + "' (known: " + KnownModels() + ")");
  const std::vector<std::string_view> known = CameraModelKeys(*named);
  for (const auto& [key, value] : keys)
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      throw std::invalid_argument("unknown key '" + key + "' for a " + std::string(model) + " camera (" +
                                  (list.empty() ? "it has no keys beyond the size" : "its keys: " + list) + ")");
    }
  CameraModel m = CameraModelFromKeys(model, width, height, [&](std::string_view key) {
    auto it = keys.find(key);
    if (it == keys.end())
      throw std::invalid_argument("missing key '" + std::string(key) + "' (a " + std::string(model) + " camera needs " +
                                  CameraModelNeeds(*named) + ")");
    return it->second;
  });
  return Camera(width, height, std::move(m), fov_deg);
}

std::string CheckCamera(int width, int height, const CameraModel& model, std::optional<double> fov_deg) {
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536)
    return "image size " + std::to_string(width) + "x" + std::to_string(height) +
           " is invalid (need 1..65536 per side)";
  if (fov_deg && (!Finite(*fov_deg) || *fov_deg <= 0 || *fov_deg > 360))
    return "fov must be in (0, 360] degrees (fov=" + std::to_string(*fov_deg) + ")";
  return std::visit([&](const auto& m) { return m.Check(width, height); }, model);
}

Camera::Camera(int width, int height, CameraModel model, std::optional<double> fov_deg)
    : width_(width), height_(height), model_(std::move(model)), fov_deg_(fov_deg) {
  if (std::string e = CheckCamera(width_, height_, model_, fov_deg_); !e.empty())
    throw std::invalid_argument(std::string(model_name()) + " camera: " + e);
  params_ = MakeParams(width_, height_, model_, fov_deg_);
}

std::string_view Camera::model_name() const {
  return std::visit([](const auto& m) { return kCameraModelName<std::decay_t<decltype(m)>>; }, model_);
}

std::optional<Vec2> Camera::project(const Vec3& p) const {
  return VisitMath([&](const auto& math) { return math.project(p); });
}

std::optional<Vec3> Camera::unproject(const Vec2& px) const {
  return VisitMath([&](const auto& math) { return math.unproject(px); });
}

double Camera::field_of_view_deg() const {
  if (is_equirect()) return fov_deg_.value_or(360.0);
  return VisitMath([&](const auto& math) {
    double max_angle = 0;
    auto visit_px = [&](double u, double v) {
      if (auto r = math.unproject({u, v})) max_angle = std::max(max_angle, std::acos(std::clamp(r->z(), -1.0, 1.0)));
    };
    const int n = 2048;
    for (int i = 0; i <= n; ++i) {
      double u = width_ * double(i) / n, v = height_ * double(i) / n;
      visit_px(u, 0), visit_px(u, height_), visit_px(0, v), visit_px(width_, v);
      visit_px(u, height_ / 2.0), visit_px(width_ / 2.0, v);
    }
    return 2 * max_angle * 180.0 / M_PI;
  });
}

shared::f32::CameraParams Camera::gpu_params() const {
  const auto& d = params_;
  shared::f32::CameraParams f{};
  f.model = d.model, f.width = d.width, f.height = d.height;
  f.fx = float(d.fx), f.fy = float(d.fy), f.cx = float(d.cx), f.cy = float(d.cy);
  f.k0 = float(d.k0), f.k1 = float(d.k1), f.k2 = float(d.k2), f.k3 = float(d.k3);
  f.cos_half_fov = float(d.cos_half_fov), f.w1 = float(d.w1), f.theta_max = float(d.theta_max);
  f.r_max = float(std::min(d.r_max, 1e30));
  return f;
}

std::string Camera::Describe() const {
  std::ostringstream s;
  s << model_name() << ' ' << width_ << 'x' << height_;
  std::visit(
      [&](const auto& m) {
        if constexpr (requires { m.Describe(s, width_, height_); }) m.Describe(s, width_, height_);
        else ForEachKey(m, [&](std::string_view key, double v) { s << ' ' << key << '=' << v; });
      },
      model_);
  if (fov_deg_) s << " fov=" << *fov_deg_;
  return s.str();
}

std::ostream& operator<<(std::ostream& os, const Camera& camera) { return os << camera.Describe(); }

}  // namespace vircam
