// The lidar simulator (engine/core/lidar.h, host/lidar/lidar_scan.h) on the CPU caster, against
// analytic scenes: a box room's walls and a sphere (ranges, beam elevations, point counts), the
// noise's statistics and seeding, motion distortion, the PLY files and the run's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/core/lidar.h"
#include "host/dataset/pose.h"
#include "host/lidar/lidar_scan.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

// The room: x in [-5, 5], y in [-4, 3], z in [-1.5, 2.5] (metres, the sensor's frame at identity).
const Eigen::Vector3d kLo(-5, -4, -1.5), kHi(5, 3, 2.5);
Mesh Room() { return MakeBox(kLo.cast<float>(), kHi.cast<float>()); }

// Distance along the unit ray from `o` (inside the room) to its wall.
double RoomRange(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double t = INFINITY;
  for (int k = 0; k < 3; ++k)
    if (d[k] != 0) t = std::min(t, ((d[k] > 0 ? kHi[k] : kLo[k]) - o[k]) / d[k]);
  return t;
}
// Distance of a point inside (or near) the room to its nearest wall.
double WallDistance(const Eigen::Vector3d& p) {
  double m = INFINITY;
  for (int k = 0; k < 3; ++k) m = std::min({m, std::abs(p[k] - kLo[k]), std::abs(p[k] - kHi[k])});
  return m;
}

LidarModel Quiet(std::string_view preset) {
  LidarModel m = LidarPreset(preset);
  m.range_noise_m = 0;
  return m;
}

Eigen::Isometry3d At(const Eigen::Vector3d& t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = t;
  return p;
}

LidarScan ScanOnce(const LidarScanner& s, const LidarModel& m, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                   const LidarScanOptions& o = {}) {
  return s.Scan(m, std::span(&a, 1), std::span(&b, 1), o).at(0);
}

// From the room's centre (off-centre on purpose), without noise: each return's range equals the
// analytic distance to the wall along its ray within 1e-4 m, its elevation is its ring's, its time
// its column's; with the max range cut to 4.5 m, the count is beams x columns minus exactly the
// rays whose wall lies beyond 4.5 m.
TEST(LidarScan, BoxRoomRangesElevationsAndCount) {
  const Mesh room = Room();
  const LidarScanner scanner(room, {}, nullptr);
  for (const char* preset : {"vlp16", "hdl32"}) {
    LidarModel m = Quiet(preset);
    m.max_range_m = 4.5;
    const Eigen::Vector3d o(0.3, -0.2, 0.1);
    const LidarScan s = ScanOnce(scanner, m, At(o), At(o));
    size_t expected = 0;
    for (int c = 0; c < m.columns; ++c)
      for (int r = 0; r < m.beams(); ++r) expected += RoomRange(o, m.Direction(r, c)) < m.max_range_m;
    EXPECT_EQ(s.size(), expected) << preset;
    EXPECT_GT(expected, size_t(m.beams()) * m.columns / 4);
    EXPECT_LT(expected, size_t(m.beams()) * m.columns);
    double worst = 0, worst_elev = 0;
    const double dt = m.period_s() / m.columns;
    for (size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector3d p = s.points[i].cast<double>();
      const double range = p.norm();
      ASSERT_LT(s.ring[i], m.beams());
      const double elev = std::asin(p.z() / range) * 180 / std::numbers::pi;
      worst_elev = std::max(worst_elev, std::abs(elev - m.elevations_deg[s.ring[i]]));
      // The column from the time; the ray from ring and column; the wall along it.
      const int c = int(std::lround(s.time[i] / dt));
      ASSERT_NEAR(s.time[i], c * dt, 1e-7);
      const Eigen::Vector3d d = m.Direction(s.ring[i], c);
      EXPECT_LT((p / range - d).norm(), 1e-6);
      worst = std::max(worst, std::abs(range - RoomRange(o, d)));
      EXPECT_GE(s.intensity[i], 0.f);
      EXPECT_LE(s.intensity[i], 1.f);
    }
    std::printf("%s: %zu returns, worst range error %.2e m, worst elevation error %.2e deg\n", preset, s.size(), worst,
                worst_elev);
    EXPECT_LT(worst, 1e-4) << preset;
    EXPECT_LT(worst_elev, 1e-4) << preset;
  }
  EXPECT_EQ(Quiet("vlp16").elevations_deg.front(), -15);
  EXPECT_EQ(Quiet("vlp16").elevations_deg.back(), 15);
  EXPECT_NEAR(Quiet("hdl32").elevations_deg.back(), 10.67, 1e-9);
}

// A sphere of radius 2 at 6 m ahead: the rays that meet the exact sphere at under 60 degrees of
// incidence all hit the tessellation, within its bound / cos 60 of the exact range; those that
// pass it by 5 cm miss.
TEST(LidarScan, Sphere) {
  const Eigen::Vector3d c(6, 0, 0);
  const double radius = 2;
  const int rings = 64, segments = 128;
  const Mesh sphere = MakeUvSphere(c.cast<float>(), float(radius), rings, segments);
  const LidarScanner scanner(sphere, {}, nullptr);
  const LidarModel m = Quiet("vlp16");
  const LidarScan s = ScanOnce(scanner, m, At({0, 0, 0}), At({0, 0, 0}));
  // The exact sphere: |t d - c| = radius, t = d.c - sqrt((d.c)^2 - |c|^2 + r^2).
  const double tolerance = UvSphereMaxRelativeError(rings, segments) * radius / std::cos(60 * std::numbers::pi / 180);
  size_t inner = 0, hits_inner = 0, outer = 0, hits_outer = 0;
  const double dt = m.period_s() / m.columns;
  std::vector<std::vector<bool>> hit(m.columns, std::vector<bool>(m.beams(), false));
  for (size_t i = 0; i < s.size(); ++i) {
    const int col = int(std::lround(s.time[i] / dt));
    hit[col][s.ring[i]] = true;
    const Eigen::Vector3d d = m.Direction(s.ring[i], col);
    const double b = d.dot(c), disc = b * b - c.squaredNorm() + radius * radius;
    ASSERT_GT(disc, -0.5) << "a return far from the sphere";
    const bool inner_ray = (c - b * d).norm() < radius * std::sin(60 * std::numbers::pi / 180);
    if (inner_ray) {
      EXPECT_NEAR(s.points[i].cast<double>().norm(), b - std::sqrt(disc), tolerance);
    }
  }
  for (int col = 0; col < m.columns; ++col)
    for (int r = 0; r < m.beams(); ++r) {
      const Eigen::Vector3d d = m.Direction(r, col);
      // Distance from the sphere's centre to the ray's line, against the radius.
      const double miss = (c - d.dot(c) * d).norm() - radius;
      if (d.dot(c) <= 0) continue;
      // Within 60 degrees of incidence: cos(incidence) = sqrt(1 - (dist / r)^2) > 0.5.
      if ((c - d.dot(c) * d).norm() < radius * std::sin(60 * std::numbers::pi / 180)) ++inner, hits_inner += hit[col][r];
      if (miss > 0.05) ++outer, hits_outer += hit[col][r];
    }
  EXPECT_GT(inner, 300u);
  EXPECT_EQ(hits_inner, inner);
  EXPECT_EQ(hits_outer, 0u);
}

// Range noise: residuals against the analytic range have the preset's sigma within 10 % and zero
// mean (within 4 standard errors), over one scan of ~28 800 returns; the same seed gives the same
// scan, another seed another one; dropout loses its share of returns (within 4 standard errors).
TEST(LidarScan, NoiseStatisticsAndSeeds) {
  const Mesh room = Room();
  const LidarScanner scanner(room, {}, nullptr);
  const LidarModel m = LidarPreset("vlp16");
  const Eigen::Vector3d o(0.3, -0.2, 0.1);
  const double dt = m.period_s() / m.columns;
  const LidarScan s = ScanOnce(scanner, m, At(o), At(o), {.seed = 7});
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const int c = int(std::lround(s.time[i] / dt));
    const double e = s.points[i].cast<double>().norm() - RoomRange(o, m.Direction(s.ring[i], c));
    sum += e, sum2 += e * e;
  }
  const double n = double(s.size()), mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  std::printf("noise: %zu returns, mean %.2e m, sigma %.5f m (preset %.3f)\n", s.size(), mean, sigma, m.range_noise_m);
  EXPECT_EQ(s.size(), size_t(m.beams()) * m.columns);
  EXPECT_NEAR(sigma, m.range_noise_m, 0.1 * m.range_noise_m);
  EXPECT_LT(std::abs(mean), 4 * m.range_noise_m / std::sqrt(n));

  const LidarScan again = ScanOnce(scanner, m, At(o), At(o), {.seed = 7});
  EXPECT_EQ(again.points, s.points);
  const LidarScan other = ScanOnce(scanner, m, At(o), At(o), {.seed = 8});
  EXPECT_NE(other.points, s.points);

  LidarModel lossy = m;
  lossy.dropout = 0.25;
  const LidarScan d = ScanOnce(scanner, lossy, At(o), At(o), {.seed = 7});
  const double total = double(m.beams()) * m.columns, kept = double(d.size()) / total;
  EXPECT_NEAR(kept, 0.75, 4 * std::sqrt(0.25 * 0.75 / total));
}

// A sensor moving at 2 m/s along x (0.2 m during the scan) and turning 9 degrees: each point taken
// to the world by its firing pose (the interpolated pose at its time) lies on a wall within 1e-4
// m; taken by the scan's start pose, the late points miss the walls by up to the motion; with
// deskew the points are already in the start frame and lie on the walls through the start pose.
TEST(LidarScan, MotionDistortion) {
  const Mesh room = Room();
  const LidarScanner scanner(room, {}, nullptr);
  const LidarModel m = Quiet("vlp16");
  Eigen::Isometry3d a = At({-1, 0, 0}), b = At({-0.8, 0, 0});
  b.linear() = Eigen::AngleAxisd(9 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const LidarScan s = ScanOnce(scanner, m, a, b);
  ASSERT_GT(s.size(), 20000u);
  double firing = 0, start_max = 0, start_mean = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const Eigen::Isometry3d pose = InterpolatePose(a, b, s.time[i] / m.period_s());
    firing = std::max(firing, WallDistance(pose * s.points[i].cast<double>()));
    const double e = WallDistance(a * s.points[i].cast<double>());
    start_max = std::max(start_max, e), start_mean += e / double(s.size());
  }
  std::printf("motion: off the walls by firing pose %.2e m, by start pose mean %.3f max %.3f m\n", firing, start_mean,
              start_max);
  EXPECT_LT(firing, 1e-4);
  EXPECT_GT(start_max, 0.15);
  EXPECT_GT(start_mean, 0.03);

  const LidarScan deskewed = ScanOnce(scanner, m, a, b, {.deskew = true});
  ASSERT_EQ(deskewed.size(), s.size());
  double worst = 0;
  for (size_t i = 0; i < deskewed.size(); ++i) worst = std::max(worst, WallDistance(a * deskewed.points[i].cast<double>()));
  EXPECT_LT(worst, 1e-4);
}

// Written and read back: the same numbers, bit for bit; a file of another layout is refused.
TEST(LidarScan, PlyRoundTrip) {
  testing::TempDir dir;
  const Mesh room = Room();
  const LidarScanner scanner(room, {}, nullptr);
  const LidarScan s = ScanOnce(scanner, LidarPreset("vlp16"), At({0, 0, 0}), At({0.1, 0, 0}), {.seed = 3});
  WriteLidarPly(dir / "a.ply", s);
  const LidarScan r = ReadLidarPly(dir / "a.ply");
  EXPECT_EQ(r.points, s.points);
  EXPECT_EQ(r.time, s.time);
  EXPECT_EQ(r.intensity, s.intensity);
  EXPECT_EQ(r.ring, s.ring);
  EXPECT_EQ(std::filesystem::file_size(dir / "a.ply"), testing::ReadTextFile(dir / "a.ply").find("end_header\n") + 11 + 22 * s.size());
  testing::WriteTextFile(dir / "b.ply", "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  EXPECT_THROW(ReadLidarPly(dir / "b.ply"), std::runtime_error);
  // A header claiming more vertices than the file holds, or a cut file: refused, naming why.
  std::string text = testing::ReadTextFile(dir / "a.ply");
  const size_t count_at = text.find("element vertex ") + 15;
  testing::WriteTextFile(dir / "c.ply", text.substr(0, count_at) + "99999999999999999" + text.substr(text.find('\n', count_at)));
  EXPECT_THROW(ReadLidarPly(dir / "c.ply"), std::runtime_error);
  testing::WriteTextFile(dir / "d.ply", text.substr(0, text.size() - 5));
  try {
    ReadLidarPly(dir / "d.ply");
    ADD_FAILURE() << "a cut file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

// A run: poses.txt gives sensor_from_world at each scan's start; a scan far from any geometry (the
// last one, which stands still at 500 m) fails alone, naming the reason; an empty trajectory or a
// NaN pose is refused before anything is written.
TEST(LidarScan, RunFilesAndErrors) {
  testing::TempDir dir;
  const Mesh room = Room();
  const LidarScanner scanner(room, {}, nullptr);
  LidarRunOptions o{.model = Quiet("vlp16")};
  const std::vector<Eigen::Isometry3d> traj = {At({0, 0, 0}), At({0.2, 0, 0}), At({500, 0, 0})};
  Job job("lidar", {});
  WriteLidarRun(scanner, traj, o, dir / "lidar", job);
  EXPECT_EQ(job.summary().written, 2u);
  ASSERT_EQ(job.summary().failures.size(), 1u);
  EXPECT_NE(job.summary().failures[0].reason.find("no returns: no geometry within 100 m"), std::string::npos)
      << job.summary().failures[0].reason;
  const PoseList poses = ReadPoses(dir / "lidar/poses.txt", PoseFormat::Hloc);
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[1].name, "scans/00001.ply");
  EXPECT_NEAR((poses[1].pose.center_in_world() - Eigen::Vector3d(0.2, 0, 0)).norm(), 0, 1e-12);
  EXPECT_TRUE(std::filesystem::exists(dir / "lidar/scans/00001.ply"));
  EXPECT_FALSE(std::filesystem::exists(dir / "lidar/scans/00002.ply"));
  EXPECT_NE(testing::ReadTextFile(dir / "lidar/lidar.json").find("\"scan_period_s\": 0.1"), std::string::npos);

  Job j2("lidar", {});
  EXPECT_THROW(WriteLidarRun(scanner, {}, o, dir / "x", j2), std::invalid_argument);
  std::vector<Eigen::Isometry3d> bad = traj;
  bad[1].translation().y() = NAN;
  try {
    WriteLidarRun(scanner, bad, o, dir / "y", j2);
    ADD_FAILURE() << "a NaN pose was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pose 1 has a number that is not finite"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "y"));
  LidarModel m = LidarPreset("vlp16");
  m.dropout = 1;
  EXPECT_THROW(m.Check(), std::invalid_argument);
  EXPECT_THROW(LidarPreset("vlp64"), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
