#include "engine/core/camera.h"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace vircam {
namespace {

template <class... Ts> struct Overload : Ts... { using Ts::operator()...; };
template <class... Ts> Overload(Ts...) -> Overload<Ts...>;

bool Finite(double v) { return std::isfinite(v); }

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

shared::f64::CameraParams MakeParams(int width, int height, const CameraModel& model,
                                     std::optional<double> fov_deg) {
  shared::f64::CameraParams p{};
  p.width = width;
  p.height = height;
  p.cos_half_fov = fov_deg ? std::cos(*fov_deg * M_PI / 360.0) : -2.0;
  std::visit(Overload{
                 [&](const EquirectModel&) {
                   p.model = CAM_EQUIRECT;
                   p.fx = width / (2 * M_PI);  // for reference only; the math uses width/height
                   p.fy = height / M_PI;
                   p.cx = width / 2.0;
                   p.cy = height / 2.0;
                 },
                 [&](const PinholeModel& m) {
                   p.model = CAM_PINHOLE;
                   p.fx = m.fx, p.fy = m.fy, p.cx = m.cx, p.cy = m.cy;
                 },
                 [&](const DoubleSphereModel& m) {
                   p.model = CAM_DOUBLE_SPHERE;
                   p.fx = m.fx, p.fy = m.fy, p.cx = m.cx, p.cy = m.cy, p.k0 = m.xi, p.k1 = m.alpha;
                   UnifiedBounds(m.alpha, 1.0, p);
                 },
                 [&](const KannalaBrandtModel& m) {
                   p.model = CAM_KANNALA_BRANDT;
                   p.fx = m.fx, p.fy = m.fy, p.cx = m.cx, p.cy = m.cy;
                   p.k0 = m.k[0], p.k1 = m.k[1], p.k2 = m.k[2], p.k3 = m.k[3];
                   p.theta_max = KbThetaMax(p);
                   p.r_max = shared::f64::kb_d(p, p.theta_max);
                 },
                 [&](const UnifiedModel& m) {
                   p.model = CAM_UNIFIED;
                   p.fx = m.fx, p.fy = m.fy, p.cx = m.cx, p.cy = m.cy, p.k0 = m.alpha, p.k1 = 1.0;
                   UnifiedBounds(m.alpha, 1.0, p);
                 },
                 [&](const ExtUnifiedModel& m) {
                   p.model = CAM_EXT_UNIFIED;
                   p.fx = m.fx, p.fy = m.fy, p.cx = m.cx, p.cy = m.cy, p.k0 = m.alpha, p.k1 = m.beta;
                   UnifiedBounds(m.alpha, m.beta, p);
                 },
                 [&](const RadTanModel& m) {
                   p.model = CAM_RADTAN;
                   p.fx = m.fx, p.fy = m.fy, p.cx = m.cx, p.cy = m.cy;
                   p.k0 = m.k1, p.k1 = m.k2, p.k2 = m.p1, p.k3 = m.p2, p.theta_max = m.k3;
                   p.r_max = RtRadiusMax(p);
                 },
                 [&](const CubeModel& m) {
                   p.model = CAM_CUBE;
                   p.k0 = m.layout == CubeLayout::Dice ? 1 : 0;
                   const double face = m.layout == CubeLayout::Dice ? height / 3 : height;
                   p.fx = p.fy = face / 2;  // each face's focal length, for reference only
                   p.cx = width / 2.0;
                   p.cy = height / 2.0;
                 },
                 [&](const FovModel& m) {
                   p.model = CAM_FOV;
                   p.fx = m.fx, p.fy = m.fy, p.cx = m.cx, p.cy = m.cy, p.k0 = m.w;
                   p.w1 = 2 * std::tan(m.w / 2);
                   p.r_max = M_PI / m.w;
                 },
             },
             model);
  return p;
}

}  // namespace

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
  return {EquirectModel::kName,      PinholeModel::kName, DoubleSphereModel::kName,
          KannalaBrandtModel::kName, UnifiedModel::kName, ExtUnifiedModel::kName,
          RadTanModel::kName,        FovModel::kName,     CubeModel::kName};
}

std::string CheckCamera(int width, int height, const CameraModel& model, std::optional<double> fov_deg) {
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536)
    return "image size " + std::to_string(width) + "x" + std::to_string(height) +
           " is invalid (need 1..65536 per side)";
  if (fov_deg && (!Finite(*fov_deg) || *fov_deg <= 0 || *fov_deg > 360))
    return "fov must be in (0, 360] degrees (fov=" + std::to_string(*fov_deg) + ")";
  return std::visit(
      Overload{
          [&](const EquirectModel&) -> std::string {
            return width == 2 * height ? "" : "an equirect image must be twice as wide as high (got " +
                                                  std::to_string(width) + "x" + std::to_string(height) + ")";
          },
          [&](const PinholeModel& m) { return CheckFocal(m.fx, m.fy, m.cx, m.cy); },
          [&](const DoubleSphereModel& m) {
            std::string e = CheckFocal(m.fx, m.fy, m.cx, m.cy);
            if (e.empty() && (!Finite(m.xi) || m.xi < -1 || m.xi > 1))
              e = "xi must be in [-1, 1] (xi=" + std::to_string(m.xi) + ")";
            return e.empty() ? CheckAlpha(m.alpha) : e;
          },
          [&](const KannalaBrandtModel& m) {
            std::string e = CheckFocal(m.fx, m.fy, m.cx, m.cy);
            for (double k : m.k)
              if (e.empty() && !Finite(k)) e = "distortion coefficients k1..k4 must be finite";
            return e;
          },
          [&](const UnifiedModel& m) {
            std::string e = CheckFocal(m.fx, m.fy, m.cx, m.cy);
            return e.empty() ? CheckAlpha(m.alpha) : e;
          },
          [&](const ExtUnifiedModel& m) {
            std::string e = CheckFocal(m.fx, m.fy, m.cx, m.cy);
            if (e.empty()) e = CheckAlpha(m.alpha);
            if (e.empty() && (!Finite(m.beta) || m.beta <= 0))
              e = "beta must be positive (beta=" + std::to_string(m.beta) + ")";
            return e;
          },
          [&](const RadTanModel& m) {
            std::string e = CheckFocal(m.fx, m.fy, m.cx, m.cy);
            for (double k : {m.k1, m.k2, m.p1, m.p2, m.k3})
              if (e.empty() && !Finite(k)) e = "distortion coefficients k1, k2, p1, p2, k3 must be finite";
            return e;
          },
          [&](const CubeModel& m) -> std::string {
            auto layout = CubeLayoutOf(width, height);
            if (!layout) return "a cube map image must be 6 x 1 (horizon) or 4 x 3 (dice) square faces (got " +
                                std::to_string(width) + "x" + std::to_string(height) + ")";
            if (*layout != m.layout)
              return std::string("a ") + (m.layout == CubeLayout::Dice ? "dice" : "horizon") + " cube map must be " +
                     (m.layout == CubeLayout::Dice ? "4 x 3" : "6 x 1") + " faces (got " + std::to_string(width) +
                     "x" + std::to_string(height) + ")";
            return "";
          },
          [&](const FovModel& m) {
            std::string e = CheckFocal(m.fx, m.fy, m.cx, m.cy);
            if (e.empty() && (!Finite(m.w) || m.w <= 0 || m.w >= M_PI))
              e = "w must be in (0, pi) radians (w=" + std::to_string(m.w) + ")";
            return e;
          },
      },
      model);
}

Camera::Camera(int width, int height, CameraModel model, std::optional<double> fov_deg)
    : width_(width), height_(height), model_(std::move(model)), fov_deg_(fov_deg) {
  if (std::string e = CheckCamera(width_, height_, model_, fov_deg_); !e.empty())
    throw std::invalid_argument(std::string(model_name()) + " camera: " + e);
  params_ = MakeParams(width_, height_, model_, fov_deg_);
}

std::string_view Camera::model_name() const {
  return std::visit([](const auto& m) { return std::decay_t<decltype(m)>::kName; }, model_);
}

std::optional<Vec2> Camera::project(const Vec3& p) const {
  shared::f64::real2 px;
  if (!shared::f64::cam_project(params_.model, params_, {p.x(), p.y(), p.z()}, px)) return std::nullopt;
  return Vec2(px.x, px.y);
}

std::optional<Vec3> Camera::unproject(const Vec2& px) const {
  shared::f64::real3 r;
  if (!shared::f64::cam_unproject(params_.model, params_, {px.x(), px.y()}, r)) return std::nullopt;
  return Vec3(r.x, r.y, r.z);
}

double Camera::field_of_view_deg() const {
  if (is_equirect()) return fov_deg_.value_or(360.0);
  double max_angle = 0;
  auto visit_px = [&](double u, double v) {
    if (auto r = unproject({u, v})) max_angle = std::max(max_angle, std::acos(std::clamp(r->z(), -1.0, 1.0)));
  };
  const int n = 2048;
  for (int i = 0; i <= n; ++i) {
    double u = width_ * double(i) / n, v = height_ * double(i) / n;
    visit_px(u, 0), visit_px(u, height_), visit_px(0, v), visit_px(width_, v);
    visit_px(u, height_ / 2.0), visit_px(width_ / 2.0, v);
  }
  return 2 * max_angle * 180.0 / M_PI;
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
  std::visit(Overload{
                 [&](const EquirectModel&) {},
                 [&](const PinholeModel& m) { s << " fx=" << m.fx << " fy=" << m.fy << " cx=" << m.cx << " cy=" << m.cy; },
                 [&](const DoubleSphereModel& m) {
                   s << " fx=" << m.fx << " fy=" << m.fy << " cx=" << m.cx << " cy=" << m.cy << " xi=" << m.xi
                     << " alpha=" << m.alpha;
                 },
                 [&](const KannalaBrandtModel& m) {
                   s << " fx=" << m.fx << " fy=" << m.fy << " cx=" << m.cx << " cy=" << m.cy << " k=" << m.k[0]
                     << ',' << m.k[1] << ',' << m.k[2] << ',' << m.k[3];
                 },
                 [&](const UnifiedModel& m) {
                   s << " fx=" << m.fx << " fy=" << m.fy << " cx=" << m.cx << " cy=" << m.cy << " alpha=" << m.alpha;
                 },
                 [&](const ExtUnifiedModel& m) {
                   s << " fx=" << m.fx << " fy=" << m.fy << " cx=" << m.cx << " cy=" << m.cy << " alpha=" << m.alpha
                     << " beta=" << m.beta;
                 },
                 [&](const RadTanModel& m) {
                   s << " fx=" << m.fx << " fy=" << m.fy << " cx=" << m.cx << " cy=" << m.cy << " k1=" << m.k1
                     << " k2=" << m.k2 << " p1=" << m.p1 << " p2=" << m.p2 << " k3=" << m.k3;
                 },
 [&](const CubeModel& m) {
                   s << (m.layout == CubeLayout::Dice ? " dice" : " horizon") << " faces "
                     << (m.layout == CubeLayout::Dice ? height_ / 3 : height_) << "px";
                 },
                 [&](const FovModel& m) {
                   s << " fx=" << m.fx << " fy=" << m.fy << " cx=" << m.cx << " cy=" << m.cy << " w=" << m.w;
                 },
             },
             model_);
  if (fov_deg_) s << " fov=" << *fov_deg_;
  return s.str();
}

std::ostream& operator<<(std::ostream& os, const Camera& camera) { return os << camera.Describe(); }

}  // namespace vircam
