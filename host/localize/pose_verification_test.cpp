// Pose verification by view synthesis against an analytic scene: a box room whose walls carry a
// smooth grey pattern, imaged by ray-box intersection (independent of the code under test).
#include "host/localize/pose_verification.h"

#include <cmath>

#include <gtest/gtest.h>

namespace vircam {
namespace {

using Vec3 = Eigen::Vector3d;

const Vec3 kLo(-4, 0, -5), kHi(4, 3, 5);

double Pattern(const Vec3& p) { return 0.5 + 0.2 * std::sin(3 * p.x() + 2 * p.y()) * std::cos(2.5 * p.z() + p.y()) + 0.1 * std::sin(5 * p.y()); }

// Range from inside the box to its wall along unit direction d.
double RangeToWall(const Vec3& o, const Vec3& d) {
  double t = INFINITY;
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 1e-12) t = std::min(t, (kHi[k] - o[k]) / d[k]);
    if (d[k] < -1e-12) t = std::min(t, (kLo[k] - o[k]) / d[k]);
  }
  return t;
}

// The image (U8 grey) and range map (F32) an equirect camera at `pose` sees.
std::pair<Image, Image> Render(const Camera& cam, const Pose& pose) {
  Image img(cam.width(), cam.height(), 1, PixelType::U8), depth(cam.width(), cam.height(), 1, PixelType::F32);
  const Eigen::Isometry3d world_from_cam = pose.world_from_cam();
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const Vec3 ray = *cam.unproject({x + 0.5, y + 0.5});
      const Vec3 d = world_from_cam.rotation() * ray;
      const double t = RangeToWall(world_from_cam.translation(), d);
      depth.at<float>(x, y, 0) = float(t);
      img.at<uint8_t>(x, y, 0) = uint8_t(std::lround(255 * Pattern(world_from_cam.translation() + t * d)));
    }
  return {img, depth};
}

Pose At(const Vec3& centre, double yaw) {
  return Pose::FromWorldFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vec3::UnitY())), centre);
}

TEST(PoseVerification, TheTruePoseExplainsTheQueryAndAShiftedOneDoesNot) {
  const Camera ref_cam = Camera::Equirect(256, 128);
  const Pose ref_pose = At({0, 1.5, 0}, 0.3);
  const auto [ref_img, ref_depth] = Render(ref_cam, ref_pose);
  const VerificationView view = MakeVerificationView(ref_img, ref_cam, ref_pose, ref_depth, {.reference_width = 256});
  // Every sample but those across the box's edges (a range step above 50% in 3 x 3 pixels).
  ASSERT_GT(view.points_in_world.size(), 256u * 128u * 9 / 10);
  for (const Eigen::Vector3f& p : view.points_in_world) {
    // On a wall: one coordinate at the box's bound.
    const Vec3 q = p.cast<double>();
    double off = INFINITY;
    for (int k = 0; k < 3; ++k) off = std::min({off, std::abs(q[k] - kLo[k]), std::abs(q[k] - kHi[k])});
    ASSERT_LT(off, 1e-4) << q.transpose();
  }
  const Camera query_cam = Camera::Equirect(128, 64);
  const Pose truth = At({1.5, 1.2, 2}, -1.1);
  const Image query_img = Render(query_cam, truth).first;
  const int cell = VerificationCellPixels(query_cam, 256);
  EXPECT_EQ(cell, 1);  // 1.5 reference samples (1.4 deg each) are 0.75 query pixels (2.8 deg)
  const VerificationQuery q = MakeVerificationQuery(query_img, query_cam, cell);
  const VerificationView* refs[] = {&view};
  const ViewConsistency good = ScoreViewConsistency(q, truth, refs);
  const ViewConsistency shifted = ScoreViewConsistency(q, At({1.5, 1.2, 1}, -1.1), refs);
  const ViewConsistency turned = ScoreViewConsistency(q, At({1.5, 1.2, 2}, -0.9), refs);
  std::printf("NCC true %.3f (coverage %.2f), 1 m off %.3f, 11.5 deg off %.3f\n", good.ncc, good.coverage, shifted.ncc, turned.ncc);
  EXPECT_GT(good.ncc, 0.9);
  EXPECT_GT(good.coverage, 0.5);  // forward splats leave holes where the query is nearer a wall than the reference (measured 0.61)
  EXPECT_LT(shifted.ncc, good.ncc - 0.3);
  EXPECT_LT(turned.ncc, good.ncc - 0.3);
  const PoseVerificationOptions opt{.candidates = 3};
  const ViewConsistency scores[] = {shifted, good, turned};
  EXPECT_EQ(ChooseVerifiedCandidate(scores, opt), 1u);
  // A candidate that sees too little of the references does not win on a high NCC alone.
  ViewConsistency narrow = good;
  narrow.coverage = 0.1;
  const ViewConsistency scores2[] = {shifted, narrow};
  EXPECT_EQ(ChooseVerifiedCandidate(scores2, opt), 0u);
}

}  // namespace
}  // namespace vircam
