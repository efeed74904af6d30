// host/groundtruth: ICP, TSDF fusion, trajectory error and the scan files, on a box room whose
// every range is known in closed form (ray against axis-aligned planes).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/bvh.h"
#include "engine/core/mesh_io.h"
#include "host/groundtruth/registration.h"
#include "host/groundtruth/scan.h"
#include "host/groundtruth/trajectory_error.h"
#include "host/groundtruth/tsdf.h"
#include "host/lidar/lidar_scan.h"
#include "tests/support/test_support.h"

namespace vircam::groundtruth {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;
constexpr double kDeg = std::numbers::pi / 180;

// The room [-4, 4] x [-1.5, 1.5] x [-3, 3] (inside), with a solid box [1, 2] x [-1.5, -0.5] x
// [0.5, 1.5] on its floor so that no symmetry of the room fits a wrong pose.
const Vector3d kRoomLo(-4, -1.5, -3), kRoomHi(4, 1.5, 3), kBoxLo(1, -1.5, 0.5), kBoxHi(2, -0.5, 1.5);

std::optional<double> Range(const Vector3d& o, const Vector3d& d) {
  double exit = INFINITY;  // leaving the room through the nearest wall
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 1e-12) exit = std::min(exit, (kRoomHi[a] - o[a]) / d[a]);
    if (d[a] < -1e-12) exit = std::min(exit, (kRoomLo[a] - o[a]) / d[a]);
  }
  double t0 = 0, t1 = INFINITY;  // entering the box (slabs)
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < kBoxLo[a] || o[a] > kBoxHi[a]) t0 = INFINITY;
      continue;
    }
    double ta = (kBoxLo[a] - o[a]) / d[a], tb = (kBoxHi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  const double t = t0 <= t1 && t0 > 0 ? std::min(t0, exit) : exit;
  return std::isfinite(t) ? std::optional<double>(t) : std::nullopt;
}

// A spinning-lidar-like scan of the room from world_from_sensor: `rings` beams over +-75°
// elevation, one firing per degree of azimuth, points in the sensor frame, time 0.
LidarScan ScanRoom(const Eigen::Isometry3d& world_from_sensor, int rings = 61, double azimuth_step_deg = 1.0,
                   double phase_deg = 0.0) {
  LidarScan scan;
  for (int r = 0; r < rings; ++r) {
    const double el = (-75 + 150.0 * r / (rings - 1)) * kDeg;
    for (double az = phase_deg; az < 360 + phase_deg - 1e-9; az += azimuth_step_deg) {
      const Vector3d d_in_sensor(std::cos(el) * std::sin(az * kDeg), -std::sin(el), std::cos(el) * std::cos(az * kDeg));
      const Vector3d d = world_from_sensor.linear() * d_in_sensor;
      const auto t = Range(world_from_sensor.translation(), d);
      if (!t) continue;
      scan.points.push_back((*t * d_in_sensor).cast<float>());
      scan.time.push_back(0);
      scan.intensity.push_back(1);
      scan.ring.push_back(static_cast<uint16_t>(r));
    }
  }
  return scan;
}

Eigen::Isometry3d WorldFromSensor(const Vector3d& c, double yaw_deg, double pitch_deg = 0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw_deg * kDeg, Vector3d::UnitY()) * Eigen::AngleAxisd(pitch_deg * kDeg, Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = c;
  return t;
}

double AngleDeg(const Eigen::Matrix3d& r) { return Eigen::AngleAxisd(r).angle() / kDeg; }

TEST(Icp, RecoversAKnownRigidTransformOfABoxRoomScan) {
  // Target: a scan from A in the world frame; source: a scan from B (other firings: phase 0.5°)
  // in B's frame. ICP from a guess 0.25 m and 4° off must find world_from_B.
  const Eigen::Isometry3d world_from_a = WorldFromSensor({-1, 0.2, 0.5}, 10);
  const Eigen::Isometry3d world_from_b = WorldFromSensor({0.6, 0.1, -0.8}, 37, 3);
  std::vector<Vector3d> target;
  for (const auto& p : ScanRoom(world_from_a).points) target.push_back(world_from_a * p.cast<double>());
  const std::vector<Vector3d> source = ToDouble(ScanRoom(world_from_b, 61, 1.0, 0.5));
  Eigen::Isometry3d guess = world_from_b * WorldFromSensor({0.15, -0.1, 0.17}, 4);
  IcpOptions options;
  options.source_voxel = 0.05;
  options.normal_radius = 0.3;
  const IcpResult r = AlignPointToPlane(source, target, guess, options);
  const Eigen::Isometry3d error = world_from_b.inverse() * r.target_from_source;
  std::printf("ICP error: %.3g mm, %.3g deg, fitness %.3f, rmse %.3g mm\n", error.translation().norm() * 1e3,
              AngleDeg(error.linear()), r.fitness, r.inlier_rmse * 1e3);
  EXPECT_LT(error.translation().norm(), 1e-3);
  EXPECT_LT(AngleDeg(error.linear()), 0.05);
  EXPECT_GT(r.fitness, 0.7);  // the rest of B's scan is hidden from A (behind the box)
}

TEST(Icp, ScanToMapMappingRemovesTheOdometryDrift) {
  PoseList exact;
  for (int i = 0; i < 6; ++i)
    exact.push_back({"scans/" + std::to_string(i) + ".ply",
                     Pose::FromWorldFromCam(WorldFromSensor({-2.0 + 0.7 * i, 0.1 * std::sin(i), 0.3 * i - 1}, 15.0 * i))});
  std::vector<LidarScan> scans;
  for (const NamedPose& p : exact) scans.push_back(ScanRoom(p.pose.world_from_cam(), 31, 2.0));
  const PoseList guess = DriftingGuess(exact, 0.05, 1.0, 7);
  MappingOptions options;
  options.deskew = false;
  const MappingResult m = MapScans(scans, guess, 0, options);
  const TrajectoryError before = CompareTrajectories(guess, exact, false);
  const TrajectoryError after = CompareTrajectories(m.poses, exact, false);
  std::printf("ATE of the guess %.3g m, after mapping %.3g m; RPE %.3g m %.3g deg\n", before.ate.rmse, after.ate.rmse,
              after.rpe_translation.rmse, after.rpe_rotation.rmse);
  EXPECT_GT(before.ate.rmse, 0.03);
  EXPECT_LT(after.ate.rmse, 2e-3);
  EXPECT_LT(after.rpe_rotation.rmse, 0.05);
}

TEST(Deskew, UndoesAConstantVelocityMotion) {
  // A sensor moving 1 m along x over one period: a point seen at time t in the frame of that time
  // is back where the scan-start frame sees it.
  Eigen::Isometry3d start_from_end = Eigen::Isometry3d::Identity();
  start_from_end.translation() = Vector3d(1, 0, 0);
  start_from_end.linear() = Eigen::AngleAxisd(10 * kDeg, Vector3d::UnitY()).toRotationMatrix();
  LidarScan scan;
  const Vector3d p_start(2, 0.5, 3);
  for (double s : {0.0, 0.25, 0.5, 1.0}) {
    Eigen::Isometry3d start_from_t = Eigen::Isometry3d::Identity();
    start_from_t.translation() = s * Vector3d(1, 0, 0);
    start_from_t.linear() = Eigen::AngleAxisd(s * 10 * kDeg, Vector3d::UnitY()).toRotationMatrix();
    scan.points.push_back((start_from_t.inverse() * p_start).cast<float>());
    scan.time.push_back(static_cast<float>(0.1 * s));
    scan.intensity.push_back(0);
    scan.ring.push_back(0);
  }
  for (const Vector3d& p : Deskew(scan, start_from_end, 0.1)) EXPECT_LT((p - p_start).norm(), 1e-6);
}

TEST(Tsdf, FusedBoxRoomDepthIsWithinABoundOfExact) {
  // 10 cm voxels (5 cm gives about the same depth error here, in twice the time), 192 px faces
  // (0.47° pixels), splats of 1.2° over beams 1.25° apart.
  TsdfOptions options;
  options.voxel = 0.1;
  options.face_size = 192;
  std::vector<std::vector<Vector3d>> points;
  PoseList poses;
  for (const Vector3d& c : {Vector3d(-2, 0, -1), Vector3d(2.5, 0.3, -1.5), Vector3d(0, -0.2, 1.8), Vector3d(-3, 0.2, 2)}) {
    const Eigen::Isometry3d w = WorldFromSensor(c, 20 * c.x());
    points.push_back(ToDouble(ScanRoom(w, 121, 1.0)));
    poses.push_back({"s", Pose::FromWorldFromCam(w)});
  }
  FuseStats stats;
  const Mesh fused = FuseScans(points, poses, options, &stats);
  testing::TempDir dir;
  WriteMeshPly(dir / "mesh.ply", fused);
  const Mesh mesh = ReadMesh(dir / "mesh.ply");  // what `vircam depth --scene mesh.ply` reads
  ASSERT_EQ(mesh.triangle_count() > 0, true);
  const Bvh bvh = BuildBvh(mesh);
  // Depth from a point no scan stood at, over a sphere of rays.
  const Vector3d o(0.5, 0.1, -0.3);
  std::vector<double> err;
  int holes = 0, rays = 0;
  double signed_sum = 0;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 120; ++j) {
      const double lat = (90 - (i + 0.5) * 3) * kDeg, lon = (j + 0.5) * 3 * kDeg;
      const Vector3d d(std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon));
      const auto exact = Range(o, d);
      ASSERT_TRUE(exact);
      ++rays;
      const auto hit = Intersect(bvh, o.cast<float>(), d.cast<float>());
      if (!hit) {
        ++holes;
        continue;
      }
      err.push_back(std::abs(hit->t - *exact));
      signed_sum += hit->t - *exact;
    }
  std::sort(err.begin(), err.end());
  const double median = err[err.size() / 2], p95 = err[err.size() * 95 / 100];
  std::printf("fused %zu triangles from %zu points; depth error median %.3g mm, p95 %.3g mm, holes %d/%d, mean signed %.3g mm\n",
              mesh.triangle_count(), stats.points, median * 1e3, p95 * 1e3, holes, rays, signed_sum / err.size() * 1e3);
  EXPECT_LT(median, 0.01);
  EXPECT_LT(p95, 0.04);  // the worst are along the room's and the box's edges
  EXPECT_LT(holes, rays / 50);
}

TEST(TrajectoryError, MatchesHandComputedValues) {
  // Reference: the corners of a 2 m square, identity rotations. Estimate: the same, z moved +d,
  // -d, +d, -d. The best alignment is the identity (the offsets' centroid is 0, their
  // cross-covariance with the corners is 0), so ATE = d at every pose; every step's relative
  // motion is off by 2d, so RPE = 2d, 0°.
  const double d = 0.1;
  const std::vector<Vector3d> corners = {{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
  PoseList ref, est;
  for (int i = 0; i < 4; ++i) {
    const std::string name = std::to_string(i);
    ref.push_back({name, Pose::FromWorldFromCam(Eigen::Quaterniond::Identity(), corners[i])});
    est.push_back({name, Pose::FromWorldFromCam(Eigen::Quaterniond::Identity(), corners[i] + Vector3d(0, 0, i % 2 ? -d : d))});
  }
  for (bool align : {false, true}) {
    const TrajectoryError e = CompareTrajectories(est, ref, align);
    EXPECT_NEAR(e.ate.rmse, d, 1e-12);
    EXPECT_NEAR(e.ate.max, d, 1e-12);
    EXPECT_NEAR(e.rpe_translation.rmse, 2 * d, 1e-12);
    EXPECT_NEAR(e.rpe_rotation.max, 0, 1e-9);
    EXPECT_EQ(e.rpe_translation.count, 3u);
  }
  // A rigidly moved copy aligns to zero ATE, and its RPE is zero too.
  PoseList moved;
  const Eigen::Isometry3d s = WorldFromSensor({3, -1, 2}, 30, 10);
  for (const NamedPose& p : ref) moved.push_back({p.name, Pose::FromWorldFromCam(s * p.pose.world_from_cam())});
  const TrajectoryError m = CompareTrajectories(moved, ref, true);
  EXPECT_LT(m.ate.max, 1e-9);
  EXPECT_LT(m.rpe_translation.max, 1e-9);
  EXPECT_GT(CompareTrajectories(moved, ref, false).ate.rmse, 1.0);
  // A name without a reference is an error.
  est.push_back({"x", Pose{}});
  EXPECT_THROW(CompareTrajectories(est, ref, true), std::invalid_argument);
}

TEST(ScanFiles, RoundTripAndBadInputsGiveClearErrors) {
  testing::TempDir dir;
  const LidarScan scan = ScanRoom(Eigen::Isometry3d::Identity(), 5, 30);
  WriteLidarPly(dir / "scans/00000.ply", scan);
  const LidarScan back = ReadScan(dir / "scans/00000.ply");
  ASSERT_EQ(back.size(), scan.size());
  EXPECT_EQ(back.points[3], scan.points[3]);
  EXPECT_EQ(back.ring[7], scan.ring[7]);

  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // An empty scan.
  WriteLidarPly(dir / "scans/00001.ply", LidarScan{});
  EXPECT_NE(message([&] { ReadScan(dir / "scans/00001.ply"); }).find("00001.ply: empty scan"), std::string::npos);
  // A truncated one.
  std::string bytes = testing::ReadTextFile(dir / "scans/00000.ply");
  testing::WriteTextFile(dir / "scans/00002.ply", bytes.substr(0, bytes.size() - 5));
  EXPECT_NE(message([&] { ReadScan(dir / "scans/00002.ply"); }).find("truncated"), std::string::npos);
  // A folder without poses.
  EXPECT_NE(message([&] { OpenScanFolder(dir.path()); }).find("no poses.txt"), std::string::npos);
  // A pose with NaN.
  testing::WriteTextFile(dir / "poses.txt", "scans/00000.ply 1 0 0 0 nan 0 0\n");
  EXPECT_NE(message([&] { OpenScanFolder(dir.path()); }).find("poses.txt:1"), std::string::npos);
  // A pose naming a scan that is not there.
  testing::WriteTextFile(dir / "poses.txt", "scans/00009.ply 1 0 0 0 0 0 0\n");
  EXPECT_NE(message([&] { OpenScanFolder(dir.path()); }).find("scans/00009.ply, which does not exist"), std::string::npos);
  // Mapping an empty scan list, fusing nothing.
  EXPECT_THROW(MapScans({}, {}, 0, MappingOptions{}), std::invalid_argument);
  EXPECT_THROW(FuseScans({}, {}, TsdfOptions{}), std::runtime_error);
}


// vircam register + fuse on a tiny scan folder: four static scans of the box room.
TEST(GroundTruthCli, RegisterAndFuseATinyScanFolder) {
  testing::TempDir dir;
  const fs::path scans = dir / "lidar";
  PoseList exact;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Isometry3d w = WorldFromSensor({-2.0 + 1.1 * i, 0.1, -0.5 + 0.3 * i}, 25.0 * i);
    char name[32];
    std::snprintf(name, sizeof name, "scans/%05d.ply", i);
    exact.push_back({name, Pose::FromWorldFromCam(w)});
    WriteLidarPly(scans / name, ScanRoom(w, 31, 2.0));
  }
  WritePoses(scans / "poses.txt", exact, PoseFormat::Hloc);
  testing::WriteTextFile(scans / "lidar.json", R"({"scan_period_s": 0.1, "points_frame": "scan_start"})");
  const std::string vircam = testing::VircamBinary().string();
  const auto reg = testing::RunCommand(vircam + " register --scans " + scans.string() + " --out " + (dir / "reg").string() +
                                       " --odometry-noise 0.05,1 --seed 3");
  ASSERT_EQ(reg.exit_code, 0) << reg.err;
  EXPECT_NE(reg.out.find("4 scans (scan to map, not deskewed)"), std::string::npos) << reg.out;
  const auto j = nlohmann::json::parse(testing::ReadTextFile(dir / "reg/trajectory_error.json"));
  std::printf("register: ATE %.3g m (the guess %.3g m)\n", j["ate_m"]["rmse"].get<double>(), j["guess_ate_m"]["rmse"].get<double>());
  EXPECT_LT(j["ate_m"]["rmse"].get<double>(), 3e-3);
  EXPECT_GT(j["guess_ate_m"]["rmse"].get<double>(), 0.02);
  EXPECT_EQ(ReadPoses(dir / "reg/poses.txt", PoseFormat::Hloc).size(), 4u);
  // The map aligns a scan of it again (--map), from a guess 0.3 m and 3° off.
  const auto align = testing::RunCommand(vircam + " register --scans " + scans.string() + " --map " + (dir / "reg").string() +
                                         " --out " + (dir / "q").string());
  ASSERT_EQ(align.exit_code, 0) << align.err;
  EXPECT_LT(nlohmann::json::parse(testing::ReadTextFile(dir / "q/trajectory_error.json"))["ate_m"]["max"].get<double>(), 3e-3);

  const auto fuse = testing::RunCommand(vircam + " fuse --scans " + scans.string() + " --poses " + (dir / "reg/poses.txt").string() +
                                        " --out " + (dir / "mesh.ply").string() + " --voxel 0.1 --face-size 96 --splat 2.5");
  ASSERT_EQ(fuse.exit_code, 0) << fuse.err;
  EXPECT_GT(ReadMesh(dir / "mesh.ply").triangle_count(), 1000u);

  // Bad inputs: no poses.txt; an empty scan (and no mesh left behind).
  fs::create_directories(dir / "empty");
  const auto no_poses = testing::RunCommand(vircam + " register --scans " + (dir / "empty").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(no_poses.exit_code, 1);
  EXPECT_NE(no_poses.err.find("no poses.txt"), std::string::npos) << no_poses.err;
  WriteLidarPly(scans / "scans/00002.ply", LidarScan{});
  const auto empty = testing::RunCommand(vircam + " fuse --scans " + scans.string() + " --out " + (dir / "m2.ply").string());
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.err.find("00002.ply: empty scan"), std::string::npos) << empty.err;
  EXPECT_FALSE(fs::exists(dir / "m2.ply"));
}

}  // namespace
}  // namespace vircam::groundtruth
