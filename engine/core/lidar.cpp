// The lidar model (engine/core/lidar.h): presets, the firing pattern, pose interpolation, and
// one scan's rays and returns.
#include "engine/core/lidar.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace vircam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// SplitMix64's finaliser: a counter-based generator, so a ray's draws depend only on its key
// (never std:: distributions, whose output differs between standard libraries).
uint64_t Mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
double Uniform(uint64_t key) { return double(Mix(key) >> 11) * 0x1.0p-53; }  // [0, 1)

std::vector<double> Ramp(double first, double step, int n) {
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = first + step * i;
  return v;
}

}  // namespace

Eigen::Vector3d LidarModel::Direction(int ring, int column) const {
  const double e = elevations_deg[ring] * kDeg;
  const double a = -2.0 * std::numbers::pi * column / columns;
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

void LidarModel::Check() const {
  const auto fail = [&](const std::string& what) { throw std::invalid_argument("lidar '" + name + "': " + what); };
  if (elevations_deg.empty() || elevations_deg.size() > 65535) fail("needs 1 to 65535 beams");
  for (size_t i = 0; i < elevations_deg.size(); ++i) {
    if (!(std::abs(elevations_deg[i]) < 90)) fail("beam elevations must lie in (-90, 90) degrees");
    if (i > 0 && !(elevations_deg[i] > elevations_deg[i - 1])) fail("beam elevations must ascend (ring 0 is the lowest)");
  }
  if (columns < 1 || columns > 1000000) fail("columns must be 1 .. 1000000");
  if (!(rate_hz > 0 && rate_hz <= 1000)) fail("rate must be in (0, 1000] Hz");
  if (!(min_range_m >= 0 && max_range_m > min_range_m && std::isfinite(max_range_m)))
    fail("needs 0 <= min range < max range (finite)");
  if (!(range_noise_m >= 0 && std::isfinite(range_noise_m))) fail("range noise must be >= 0");
  if (!(dropout >= 0 && dropout < 1)) fail("dropout must be in [0, 1)");
}

std::vector<std::string> LidarPresetNames() { return {"vlp16", "hdl32"}; }

LidarModel LidarPreset(std::string_view name) {
  if (name == "vlp16")
    return {.name = "vlp16", .elevations_deg = Ramp(-15, 2, 16), .columns = 1800, .rate_hz = 10, .min_range_m = 0,
            .max_range_m = 100, .range_noise_m = 0.03, .dropout = 0};
  if (name == "hdl32")
    return {.name = "hdl32", .elevations_deg = Ramp(-30.67, 41.34 / 31, 32), .columns = 2250, .rate_hz = 10,
            .min_range_m = 0.05, .max_range_m = 100, .range_noise_m = 0.02, .dropout = 0};
  std::string names;
  for (const std::string& n : LidarPresetNames()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument("lidar preset '" + std::string(name) + "': use " + names);
}

Eigen::Matrix3d LidarFromCameraAxes() {
  Eigen::Matrix3d r;
  r << 0, 0, 1,  //  x_lidar = z_cam (forward)
      -1, 0, 0,  //  y_lidar = -x_cam (left)
      0, -1, 0;  //  z_lidar = -y_cam (up)
  return r;
}

Eigen::Isometry3d InterpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = qa.slerp(s, qb).toRotationMatrix();
  p.translation() = (1 - s) * a.translation() + s * b.translation();
  return p;
}

std::vector<CastRay> LidarScanRays(const LidarModel& model, const Eigen::Isometry3d& start, const Eigen::Isometry3d& end) {
  model.Check();
  const int beams = model.beams();
  std::vector<CastRay> rays(size_t(model.columns) * beams);
  for (int c = 0; c < model.columns; ++c) {
    const Eigen::Isometry3d pose = InterpolatePose(start, end, double(c) / model.columns);
    const Eigen::Vector3f o = pose.translation().cast<float>();
    for (int r = 0; r < beams; ++r) {
      const Eigen::Vector3f d = (pose.linear() * model.Direction(r, c)).normalized().cast<float>();
      rays[size_t(c) * beams + r] = {{o.x(), o.y(), o.z()}, float(model.min_range_m), {d.x(), d.y(), d.z()},
                                     float(model.max_range_m)};
    }
  }
  return rays;
}

LidarScan LidarScanFromHits(const LidarModel& model, const Eigen::Isometry3d& start, std::span<const CastRay> rays, std::span<const RayListHit> hits, const Mesh& mesh,
                            std::span<const float> triangle_albedo, const LidarScanOptions& o) {
  model.Check();
  const int beams = model.beams();
  const size_t n = size_t(model.columns) * beams;
  if (rays.size() != n || hits.size() != n)
    throw std::invalid_argument("lidar: a scan of '" + model.name + "' has " + std::to_string(n) + " rays, got " +
                                std::to_string(rays.size()) + " rays and " + std::to_string(hits.size()) + " hits");
  if (!triangle_albedo.empty() && triangle_albedo.size() != mesh.triangle_count())
    throw std::invalid_argument("lidar: triangle_albedo needs one value per mesh triangle");
  const Eigen::Isometry3d start_from_world = start.inverse();
  LidarScan scan;
  const uint64_t scan_key = Mix(Mix(o.seed) ^ o.scan_index);
  for (int c = 0; c < model.columns; ++c) {
    const float t = float(model.column_time_s(c));
    for (int r = 0; r < beams; ++r) {
      const size_t i = size_t(c) * beams + r;
      const RayListHit& h = hits[i];
      if (h.triangle == kNoHit) continue;
      if (h.triangle >= mesh.triangle_count()) throw std::invalid_argument("lidar: a hit names no mesh triangle");
      const uint64_t key = Mix(scan_key ^ Mix(i));
      if (model.dropout > 0 && Uniform(key ^ 1) < model.dropout) continue;
      double range = h.range;
      if (model.range_noise_m > 0) {
        // Box-Muller on two uniforms of the ray's own key.
        const double u1 = 1.0 - Uniform(key ^ 2), u2 = Uniform(key ^ 3);
        range += model.range_noise_m * std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
      }
      if (!(range > model.min_range_m && range < model.max_range_m)) continue;
      const Eigen::Vector3d dir_world(rays[i].dir[0], rays[i].dir[1], rays[i].dir[2]);
      const std::array<uint32_t, 3>& tri = mesh.triangles[h.triangle];
      const Eigen::Vector3d a = mesh.positions[tri[0]].cast<double>(), b = mesh.positions[tri[1]].cast<double>(),
                            cc = mesh.positions[tri[2]].cast<double>();
      const Eigen::Vector3d normal = (b - a).cross(cc - a).normalized();
      const double albedo = triangle_albedo.empty() ? 1.0 : double(triangle_albedo[h.triangle]);
      Eigen::Vector3d p;
      if (o.deskew) {
        const Eigen::Vector3d org(rays[i].org[0], rays[i].org[1], rays[i].org[2]);
        p = start_from_world * (org + range * dir_world);
      } else {
        p = range * model.Direction(r, c);
      }
      scan.points.push_back(p.cast<float>());
      scan.time.push_back(t);
      scan.intensity.push_back(float(std::clamp(albedo * std::abs(normal.dot(dir_world)), 0.0, 1.0)));
      scan.ring.push_back(uint16_t(r));
    }
  }
  return scan;
}

}  // namespace vircam
