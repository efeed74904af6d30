#include "host/localize/pose_solver.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/camera_file.h"
#include "host/localize/synthetic.h"
#include "host/metrics/metrics.h"

namespace vircam {
namespace {

using Vec3 = Eigen::Vector3d;

// Every camera model, the 360Loc presets first (their 360 camera's bearings cover the sphere).
std::vector<Camera> AllModels() {
  std::vector<Camera> cams;
  for (const char* name : {"360", "pinhole", "fisheye1", "fisheye2", "fisheye3"}) cams.push_back(*CameraPreset(name));
  cams.push_back(Camera(800, 800, KannalaBrandtModel{250, 250, 400, 400, {0.05, -0.01, 0.002, 0}}));
  cams.push_back(Camera(800, 800, UnifiedModel{300, 300, 400, 400, 0.6}));
  cams.push_back(Camera(800, 800, ExtUnifiedModel{300, 300, 400, 400, 0.62, 1.1}));
  cams.push_back(Camera(640, 480, RadTanModel{500, 500, 320, 240, -0.2, 0.05, 0.001, -0.001, 0}));
  cams.push_back(Camera(800, 800, FovModel{300, 300, 400, 400, 0.9}));
  return cams;
}

Pose TruePose() {
  const Eigen::Quaterniond world_from_cam(Eigen::AngleAxisd(0.7, Vec3(0.2, 1, -0.3).normalized()));
  return Pose::FromWorldFromCam(world_from_cam, Vec3(3, -1, 1.5));
}

TEST(PoseSolver, ZeroNoiseGivesTheExactPoseForEveryCameraModel) {
  for (const Camera& cam : AllModels()) {
    SCOPED_TRACE(cam.Describe());
    const auto data = MakeSyntheticCorrespondences(cam, TruePose(), {.count = 100, .seed = 3});
    PoseSolverOptions opt;
    opt.threshold_deg = 0.01;
    const auto sol = SolveAbsolutePose(data.bearings_in_cam, data.points_in_world, opt);
    ASSERT_TRUE(sol);
    const PoseError e = ComputePoseError(TruePose(), sol->cam_from_world);
    EXPECT_LT(e.translation_m, 1e-7);
    EXPECT_LT(e.rotation_deg, 1e-6);
    EXPECT_EQ(sol->inliers.size(), 100u);
    // OpenGV's own RANSAC on the same data, through the same world_from_camera conversion.
    const auto plain = OpenGvRansac(data.bearings_in_cam, data.points_in_world, 0.01, true);
    ASSERT_TRUE(plain);
    EXPECT_LT(ComputePoseError(TruePose(), plain->cam_from_world).translation_m, 1e-7);
  }
}

TEST(PoseSolver, FullSphereBearingsIncludeRaysBehindTheCamera) {
  const auto data = MakeSyntheticCorrespondences(*CameraPreset("360"), TruePose(), {.count = 200, .seed = 5});
  int behind = 0;
  for (const Vec3& f : data.bearings_in_cam) behind += f.z() < -0.5;
  EXPECT_GT(behind, 20);  // a real share of the sphere behind z = 0, and still solved exactly
  const auto sol = SolveAbsolutePose(data.bearings_in_cam, data.points_in_world, {.threshold_deg = 0.01});
  ASSERT_TRUE(sol);
  EXPECT_LT(ComputePoseError(TruePose(), sol->cam_from_world).rotation_deg, 1e-6);
}

// Noise of 0.5 px, threshold 3 px (converted per camera), 500 correspondences of which 50% or 80%
// are wrong matches. Stated accuracy: within 5 cm and 0.2° of the truth (observed: a few mm and
// hundredths of a degree), at least 95% of the true inliers found and under 1% of outliers taken.
TEST(PoseSolver, NoiseAndOutliersStayWithinTheStatedAccuracy) {
  std::vector<Camera> cams = {Camera::Equirect(2048, 1024), *CameraPreset("pinhole"), *CameraPreset("fisheye2"),
                              *CameraPreset("fisheye3")};
  for (const Camera& cam : cams) {
    for (double outliers : {0.5, 0.8}) {
      SCOPED_TRACE(cam.Describe() + " outliers " + std::to_string(outliers));
      const auto data = MakeSyntheticCorrespondences(
          cam, TruePose(), {.count = 500, .outlier_fraction = outliers, .pixel_noise = 0.5, .seed = 11});
      PoseSolverOptions opt;
      opt.threshold_deg = AngularThresholdDeg(cam, 3.0);
      const auto sol = SolveAbsolutePose(data.bearings_in_cam, data.points_in_world, opt);
      ASSERT_TRUE(sol);
      const PoseError e = ComputePoseError(TruePose(), sol->cam_from_world);
      EXPECT_LT(e.translation_m, 0.05);
      EXPECT_LT(e.rotation_deg, 0.2);
      size_t true_in = 0, false_in = 0, inliers_total = 0;
      for (bool b : data.inlier) inliers_total += b;
      for (int i : sol->inliers) (data.inlier[size_t(i)] ? true_in : false_in)++;
      EXPECT_GE(double(true_in), 0.95 * double(inliers_total));
      EXPECT_LE(double(false_in), 0.01 * double(data.inlier.size() - inliers_total));
      EXPECT_LT(sol->iterations, 10000);  // the adaptive count stopped it, not the cap
    }
  }
}

// Correspondences whose angular error is known exactly: the true direction turned by `deg`.
struct AngledData {
  std::vector<Vec3> bearings, points;
};
AngledData WithAngularErrors(const std::vector<double>& degs) {
  AngledData d;
  const Pose pose = TruePose();
  for (size_t i = 0; i < degs.size(); ++i) {
    const Vec3 dir = Vec3(std::sin(0.3 * i), 0.2 * std::cos(1.7 * i), 1).normalized();
    d.points.push_back(pose.world_from_cam() * (dir * (4.0 + i)));
    const Vec3 axis = dir.cross(Vec3(0, 1, 0)).normalized();
    d.bearings.push_back(Eigen::AngleAxisd(degs[i] * M_PI / 180, axis) * dir);
  }
  return d;
}

TEST(PoseSolver, ThresholdIsAnAngleAndOpenGvsIsOneMinusCosine) {
  const AngledData d = WithAngularErrors({0.0, 0.5, 0.99, 1.01, 3, 45, 89, 91, 150});
  const std::vector<int> within_1deg = {0, 1, 2};
  EXPECT_EQ(AngularInliers(TruePose(), d.bearings, d.points, 1.0), within_1deg);
  EXPECT_EQ(OpenGvInliers(TruePose(), d.bearings, d.points, OpenGvThreshold(1.0)), within_1deg);
  EXPECT_NEAR(OpenGvThreshold(1.0), 1.5230484e-4, 1e-10);  // 2 sin²(0.5°)
  // OpenGV's default threshold, 1.0, is 90°: every point in front of the camera is an inlier.
  EXPECT_EQ(OpenGvInliers(TruePose(), d.bearings, d.points, 1.0), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(AngularInliers(TruePose(), d.bearings, d.points, 89.5), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
}

TEST(PoseSolver, PixelThresholdsBecomeAnglesPerCamera) {
  EXPECT_DOUBLE_EQ(AngularThresholdDeg(Camera::Equirect(3600, 1800), 2.0), 0.2);
  const Camera pin(1000, 800, PinholeModel{500, 500, 500, 400});
  EXPECT_NEAR(AngularThresholdDeg(pin, 5.0), std::atan(5.0 / 500) * 180 / M_PI, 1e-12);
}

TEST(PoseSolver, SameSeedSameResultAndNoPoseWithoutSupport) {
  const auto data = MakeSyntheticCorrespondences(*CameraPreset("fisheye1"), TruePose(),
                                                 {.count = 300, .outlier_fraction = 0.7, .pixel_noise = 0.5, .seed = 2});
  PoseSolverOptions opt;
  opt.threshold_deg = AngularThresholdDeg(*CameraPreset("fisheye1"), 3.0);
  opt.seed = 42;
  const auto a = SolveAbsolutePose(data.bearings_in_cam, data.points_in_world, opt);
  const auto b = SolveAbsolutePose(data.bearings_in_cam, data.points_in_world, opt);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->inliers, b->inliers);
  EXPECT_EQ(a->cam_from_world.rotation.coeffs(), b->cam_from_world.rotation.coeffs());
  EXPECT_EQ(a->cam_from_world.translation, b->cam_from_world.translation);

  // Only wrong matches: no pose reaches min_inliers.
  const auto junk = MakeSyntheticCorrespondences(*CameraPreset("pinhole"), TruePose(), {.count = 200, .outlier_fraction = 1.0, .seed = 4});
  opt.min_inliers = 30;
  opt.threshold_deg = 0.1;
  EXPECT_FALSE(SolveAbsolutePose(junk.bearings_in_cam, junk.points_in_world, opt));
  EXPECT_FALSE(SolveAbsolutePose(std::span(junk.bearings_in_cam).first(3), std::span(junk.points_in_world).first(3), {}));
  EXPECT_THROW(SolveAbsolutePose(junk.bearings_in_cam, std::span(junk.points_in_world).first(3), {}), std::invalid_argument);
  EXPECT_THROW(SolveAbsolutePose(junk.bearings_in_cam, junk.points_in_world, {.threshold_deg = 0}), std::invalid_argument);
  EXPECT_THROW(SolveAbsolutePose(junk.bearings_in_cam, junk.points_in_world, {.confidence = 1}), std::invalid_argument);
}

TEST(PoseSolver, OpenGvUnitsUseDebiansEigenAlignment) {
  // libopengv on Debian is built for x86-64 without AVX: 16-byte static alignment. A mismatch is
  // the crash the issue describes; opengv_avx_guard (ctest) checks the compile-time guard.
  EXPECT_EQ(OpenGvUnitEigenAlignBytes(), 16);
}

}  // namespace
}  // namespace vircam

namespace vircam {
namespace {

// Two places that each explain a share of the correspondences (what a repetitive scene makes):
// the first candidate is SolveAbsolutePose's own, the second the other place, found among what the
// first leaves over.
TEST(PoseSolverCandidates, TheSecondPlaceIsTheNextCandidate) {
  const Camera cam = *CameraPreset("360");
  const Pose a = TruePose();
  const Pose b = Pose::FromWorldFromCam(Eigen::Quaterniond(a.world_from_cam().rotation()), a.center_in_world() + Vec3(5, 0, 0));
  auto da = MakeSyntheticCorrespondences(cam, a, {.count = 150, .seed = 4});
  const auto db = MakeSyntheticCorrespondences(cam, b, {.count = 100, .seed = 5});
  da.bearings_in_cam.insert(da.bearings_in_cam.end(), db.bearings_in_cam.begin(), db.bearings_in_cam.end());
  da.points_in_world.insert(da.points_in_world.end(), db.points_in_world.begin(), db.points_in_world.end());
  PoseSolverOptions opt;
  opt.threshold_deg = 0.05;
  const auto single = SolveAbsolutePose(da.bearings_in_cam, da.points_in_world, opt);
  const auto c = SolveAbsolutePoseCandidates(da.bearings_in_cam, da.points_in_world, opt, 4);
  ASSERT_TRUE(single);
  ASSERT_GE(c.size(), 2u);
  EXPECT_TRUE(c[0].cam_from_world.rotation.coeffs() == single->cam_from_world.rotation.coeffs());
  EXPECT_TRUE(c[0].cam_from_world.translation == single->cam_from_world.translation);
  EXPECT_EQ(c[0].inliers, single->inliers);
  EXPECT_LT((c[0].cam_from_world.center_in_world() - a.center_in_world()).norm(), 1e-6);
  EXPECT_LT((c[1].cam_from_world.center_in_world() - b.center_in_world()).norm(), 1e-6);
  // The second's inliers are indices into all 250: the last 100.
  EXPECT_EQ(c[1].inliers.size(), 100u);
  for (int i : c[1].inliers) EXPECT_GE(i, 150);
  EXPECT_THROW(SolveAbsolutePoseCandidates(std::span(da.bearings_in_cam).first(3), da.points_in_world, opt, 2),
               std::invalid_argument);
}

}  // namespace
}  // namespace vircam
