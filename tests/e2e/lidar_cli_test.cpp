// `vircam lidar` end to end: a box room written as OBJ, a camera trajectory in hloc: the run's
// folder (PLY scans on the analytic walls, poses.txt = sensor_from_world through the fixed
// lidar_from_camera axes, lidar.json), resume, and the clear errors (NaN in the trajectory, an
// empty one, a trajectory far from the scene).
#include <cmath>

#include <gtest/gtest.h>

#include "engine/core/lidar.h"
#include "engine/core/mesh.h"
#include "engine/core/rotation.h"
#include "host/dataset/pose.h"
#include "host/lidar/lidar_scan.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::RunCommand;
using testing::ShellQuote;

const Eigen::Vector3d kLo(-6, -1, -5), kHi(5, 3, 4);

double WallDistance(const Eigen::Vector3d& p) {
  double m = INFINITY;
  for (int k = 0; k < 3; ++k) m = std::min({m, std::abs(p[k] - kLo[k]), std::abs(p[k] - kHi[k])});
  return m;
}

class LidarCli : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::WriteObj(dir_ / "room.obj", MakeBox(kLo.cast<float>(), kHi.cast<float>(), 2));
    poses_ = {{"a.jpg", Pose::FromWorldFromCam(Eigen::Quaterniond(RotationFromYawPitchRoll(30, 0, 0)), {0.5, 0.2, -0.4})},
              {"b.jpg", Pose::FromWorldFromCam(Eigen::Quaterniond(RotationFromYawPitchRoll(40, 0, 0)), {0.7, 0.2, -0.3})}};
    WritePoses(dir_ / "traj.txt", poses_, PoseFormat::Hloc);
  }
  std::string Args(const std::string& traj = "traj.txt") const {
    return "lidar --scene " + ShellQuote(dir_ / "room.obj") + " --trajectory " + ShellQuote(dir_ / traj) +
           " --out " + ShellQuote(dir_ / "out") + " --noise 0";
  }
  testing::TempDir dir_;
  PoseList poses_;
};

// poses.txt is the camera pose with the lidar's axes (x forward = the camera's z, z up = its -y),
// to 1e-12; every point of scan 0, taken to the world by its firing pose, lies on a wall (1e-4 m).
TEST_F(LidarCli, WritesScansPosesAndModel) {
  auto r = RunCommand(testing::VircamCommand(Args()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 scans: 2 written"), std::string::npos) << r.out;
  const PoseList lidar = ReadPoses(dir_ / "out/lidar/poses.txt", PoseFormat::Hloc);
  ASSERT_EQ(lidar.size(), 2u);
  EXPECT_EQ(lidar[0].name, "scans/00000.ply");
  std::vector<Eigen::Isometry3d> world_from_sensor;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Isometry3d w = lidar[k].pose.world_from_cam();
    world_from_sensor.push_back(w);
    const Eigen::Matrix3d expect = poses_[k].pose.world_from_cam().linear() * LidarFromCameraAxes().transpose();
    EXPECT_LT((w.linear() - expect).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((w.translation() - poses_[k].pose.center_in_world()).norm(), 1e-12);
  }
  const LidarScan s = ReadLidarPly(dir_ / "out/lidar/scans/00000.ply");
  EXPECT_EQ(s.size(), 16u * 1800u);  // a closed room: every ray returns
  double worst = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const Eigen::Isometry3d pose = InterpolatePose(world_from_sensor[0], world_from_sensor[1], s.time[i] / 0.1);
    worst = std::max(worst, WallDistance(pose * s.points[i].cast<double>()));
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_NE(testing::ReadTextFile(dir_ / "out/lidar/lidar.json").find("\"preset\": \"vlp16\""), std::string::npos);
  // A rerun resumes: nothing to write.
  r = RunCommand(testing::VircamCommand(Args()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 written, 2 skipped"), std::string::npos) << r.out;
}

TEST_F(LidarCli, BadInputsGiveClearErrors) {
  testing::WriteTextFile(dir_ / "nan.txt", "a.jpg 1 0 0 0 0 0 0\nb.jpg 1 0 0 0 nan 0 0\n");
  auto r = RunCommand(testing::VircamCommand(Args("nan.txt")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not a finite number"), std::string::npos) << r.err;
  testing::WriteTextFile(dir_ / "empty.txt", "# nothing\n");
  r = RunCommand(testing::VircamCommand(Args("empty.txt")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no poses"), std::string::npos) << r.err;
  WritePoses(dir_ / "far.txt", {{"a.jpg", Pose::FromWorldFromCam(Eigen::Quaterniond::Identity(), {0, 500, 0})}}, PoseFormat::Hloc);
  r = RunCommand(testing::VircamCommand(Args("far.txt")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no returns: no geometry within 100 m of the sensor"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace vircam
