// The rig of `vircam synth --lidar` (PlanLidarRig): the lidar rides 0.15 m above the 360° camera,
// the rig's camera passes through every mapping pose at its frame time, and scans start every scan
// period.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/lidar.h"
#include "host/synth/synth.h"

namespace vircam::synth {
namespace {

// The hall with 5 mapping frames, the rig walking so that frames are `frame_step_s` apart.
struct HallRig {
  SynthOptions options;
  SynthPlan plan;
  LidarRig rig;
};
HallRig MakeHallRig(double frame_step_s) {
  const SynthScene scene = MakeSynthScene("hall", 0);
  HallRig h;
  h.options.frames = 5;
  h.options.out = "unused";
  double length = 0;
  for (size_t i = 0; i < scene.route.size(); ++i)
    length += (scene.route[(i + 1) % scene.route.size()] - scene.route[i]).cast<double>().norm();
  h.options.lidar_speed_mps = length / h.options.frames / frame_step_s;
  h.plan = PlanTrajectories(scene, h.options);
  h.rig = PlanLidarRig(scene, h.options, h.plan.mapping, 0.1);
  return h;
}

// At a walking speed that puts the frames exactly 1 s apart, scan 10k starts at frame k: there,
// world_from_lidar * lidar_from_camera is the mapping pose (1e-9); the lidar's centre is 0.15 m
// above the camera's (world +y); and the scans cover the route from frame 0 to the last frame.
TEST(SynthLidarRig, CameraPassesThroughTheMappingPoses) {
  const HallRig h = MakeHallRig(1.0);  // one frame step per second
  const SynthOptions& o = h.options;
  const SynthPlan& plan = h.plan;
  const LidarRig& rig = h.rig;
  ASSERT_EQ(rig.frame_times_s.size(), 5u);
  EXPECT_NEAR(rig.frame_times_s[4], 4.0, 1e-12);
  ASSERT_EQ(rig.world_from_lidar.size(), 42u);  // 0 .. 4.0 s, and one after the last frame
  for (size_t k = 0; k < 5; ++k) {
    const Eigen::Isometry3d camera = rig.world_from_lidar[10 * k] * rig.lidar_from_camera;
    const Eigen::Isometry3d expect = plan.mapping.poses[k].pose.world_from_cam();
    EXPECT_LT((camera.matrix() - expect.matrix()).cwiseAbs().maxCoeff(), 1e-9) << "frame " << k;
    const Eigen::Vector3d up = rig.world_from_lidar[10 * k].translation() - expect.translation();
    EXPECT_LT((up - Eigen::Vector3d(0, 0.15, 0)).norm(), 1e-9);
    // The lidar's z axis is the world's up.
    EXPECT_LT((rig.world_from_lidar[10 * k].linear().col(2) - Eigen::Vector3d::UnitY()).norm(), 1e-9);
  }
  // Between frames, consecutive scan starts are speed * period apart where the route is straight.
  EXPECT_NEAR((rig.world_from_lidar[1].translation() - rig.world_from_lidar[0].translation()).norm(),
              0.1 * o.lidar_speed_mps, 0.1 * o.lidar_speed_mps * 0.05);
}

// Frames 0.96 s apart against scans every 0.1 s: the last frame (at 3.84 s) falls between scan
// starts, so the scans go on to 3.9 s and one more (4.0 s, so that the 3.9 s scan has a next one
// to deskew it with), the rig standing at the last frame for them. Before, they stopped at 3.8 s
// and a pipeline interpolating the last frame's pose had no scan after it.
TEST(SynthLidarRig, EveryFrameLiesBetweenTwoScanStarts) {
  const HallRig h = MakeHallRig(0.96);
  const SynthOptions& o = h.options;
  const SynthPlan& plan = h.plan;
  const LidarRig& rig = h.rig;
  ASSERT_NEAR(rig.frame_times_s.back(), 3.84, 1e-9);
  ASSERT_EQ(rig.world_from_lidar.size(), 41u);  // starts 0, 0.1, ..., 3.9, 4.0 s
  const Eigen::Isometry3d last_frame = plan.mapping.poses.back().pose.world_from_cam();
  for (size_t scan : {39, 40}) {
    const Eigen::Isometry3d camera = rig.world_from_lidar[scan] * rig.lidar_from_camera;
    EXPECT_LT((camera.matrix() - last_frame.matrix()).cwiseAbs().maxCoeff(), 1e-9) << "scan " << scan;
  }
  // The scan before the last frame is on the way to it, 0.04 s of walking short.
  const Eigen::Vector3d before = (rig.world_from_lidar[38] * rig.lidar_from_camera).translation();
  EXPECT_NEAR((before - last_frame.translation()).norm(), 0.04 * o.lidar_speed_mps, 0.04 * o.lidar_speed_mps * 0.3);
}

}  // namespace
}  // namespace vircam::synth
