// `vircam synth --lidar` end to end: the rig's lidar/ folder beside the mapping images: the scans
// (host/lidar/lidar_scan.h's format), poses.txt consistent with the mapping camera_pose.json through
// rig.json's lidar_from_camera, and a rerun that resumes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/dataset/pose.h"
#include "host/lidar/lidar_scan.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::RunCommand;
using testing::ShellQuote;

TEST(SynthLidarCli, WritesTheRigsScansBesideTheMapping) {
  testing::TempDir dir;
  const std::string cmd = testing::VircamCommand("synth --scene hall --frames 2 --width 32 --queries 1 --cameras '' --lidar vlp16 "
                                                 "--lidar-speed 40 --out " + ShellQuote(dir / "out") + " --summary " +
                                                 ShellQuote(dir / "summary.json"));
  auto r = RunCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json rig = nlohmann::json::parse(testing::ReadTextFile(dir / "out/lidar/rig.json"));
  const size_t scans = rig["scans"];
  EXPECT_GT(scans, 5u);
  EXPECT_EQ(rig["walking_speed_mps"], 40.0);
  EXPECT_EQ(rig["mapping_frames"][1]["name"], "mapping/daytime_360_0/image/00001.jpg");
  Eigen::Isometry3d lidar_from_camera = Eigen::Isometry3d::Identity();
  const auto& e = rig["lidar_from_camera"];
  lidar_from_camera.linear() = Eigen::Quaterniond(e["qw"], e["qx"], e["qy"], e["qz"]).toRotationMatrix();
  lidar_from_camera.translation() = Eigen::Vector3d(e["tx"], e["ty"], e["tz"]);
  EXPECT_LT((lidar_from_camera.translation() - Eigen::Vector3d(0, 0, -0.15)).norm(), 1e-12);

  const PoseList lidar = ReadPoses(dir / "out/lidar/poses.txt", PoseFormat::Hloc);
  ASSERT_EQ(lidar.size(), scans);
  const PoseList mapping = ReadPoses(dir / "out/mapping/daytime_360_0/camera_pose.json", PoseFormat::Loc360Json);
  ASSERT_EQ(mapping.size(), 2u);
  // Scan 0 starts at mapping frame 0: sensor_from_world = lidar_from_camera * cam_from_world.
  const Eigen::Matrix4d expect = (lidar_from_camera * mapping[0].pose.cam_from_world()).matrix();
  EXPECT_LT((lidar[0].pose.cam_from_world().matrix() - expect).cwiseAbs().maxCoeff(), 1e-6);
  for (size_t k = 0; k < scans; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "scans/%05zu.ply", k);
    EXPECT_EQ(lidar[k].name, name);
  }
  const LidarScan s = ReadLidarPly(dir / "out/lidar/scans/00000.ply");
  EXPECT_GT(s.size(), 16u * 1800u * 9 / 10);  // a closed hall: nearly every ray returns
  std::vector<int> per_ring(16, 0);
  for (size_t i = 0; i < s.size(); ++i) {
    ASSERT_LT(s.ring[i], 16);
    ++per_ring[s.ring[i]];
    ASSERT_GE(s.time[i], 0.f);
    ASSERT_LT(s.time[i], 0.1f);
  }
  for (int n : per_ring) EXPECT_GT(n, 1000);
  const nlohmann::json summary = nlohmann::json::parse(testing::ReadTextFile(dir / "summary.json"));
  EXPECT_EQ(summary["details"]["lidar"]["written"], scans) << summary.dump();

  r = RunCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json again = nlohmann::json::parse(testing::ReadTextFile(dir / "summary.json"));
  EXPECT_EQ(again["details"]["lidar"]["skipped"], scans) << again.dump();
}

}  // namespace
}  // namespace vircam
