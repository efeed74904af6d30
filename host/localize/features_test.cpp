#include "host/localize/features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "host/localize/pose_solver.h"
#include "host/metrics/metrics.h"

namespace vircam {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// A blob texture: random bright and dark Gaussian spots on grey, shifted by (sx, sy) pixels.
Image Blobs(int w, int h, double sx, double sy) {
  Image img(w, h, 1, PixelType::U8);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0, 700), uy(0, 500), us(2, 7), ua(-120, 120);
  struct Blob { double x, y, s, a; };
  std::vector<Blob> blobs;
  for (int i = 0; i < 350; ++i) blobs.push_back({ux(rng), uy(rng), us(rng), ua(rng)});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double v = 128;
      for (const Blob& b : blobs) {
        const double dx = x + 0.5 - sx - b.x, dy = y + 0.5 - sy - b.y;
        if (std::abs(dx) < 4 * b.s && std::abs(dy) < 4 * b.s) v += b.a * std::exp(-(dx * dx + dy * dy) / (2 * b.s * b.s));
      }
      img.at<uint8_t>(x, y, 0) = uint8_t(std::clamp(std::lround(v), 0l, 255l));
    }
  return img;
}

// The share of matches whose keypoints differ by the shift within `tol` pixels.
double ShareWithShift(const Features& a, const Features& b, const std::vector<Match>& m, Vec2 shift, double tol) {
  int good = 0;
  for (const Match& x : m) good += (b.keypoints[size_t(x.reference)] - a.keypoints[size_t(x.query)] - shift).norm() < tol;
  return m.empty() ? 0 : double(good) / double(m.size());
}

TEST(Features, MatchesOfAShiftedImageRecoverTheShiftAtFullAndReducedWidth) {
  const Image a = Blobs(640, 480, 0, 0), b = Blobs(640, 480, 7, 3);
  for (int max_width : {0, 320}) {
    SCOPED_TRACE(max_width);
    FeatureOptions opt;
    opt.max_width = max_width;
    const Features fa = ExtractFeatures(a, opt), fb = ExtractFeatures(b, opt);
    const auto m = MatchFeatures(fa, fb);
    EXPECT_GE(m.size(), 40u);
    // At half width each detection pixel is 2 image pixels: positions come back at full scale.
    EXPECT_GE(ShareWithShift(fa, fb, m, {7, 3}, max_width ? 1.5 : 0.75), 0.9);
    for (const Vec2& k : fa.keypoints) {
      EXPECT_GE(k.x(), 0);
      EXPECT_LE(k.x(), 640);
    }
  }
}

TEST(Features, RootSiftIsTheSquareRootOfTheL1NormalisedSift) {
  const Image a = Blobs(320, 240, 0, 0);
  FeatureOptions plain;
  plain.root_sift = false;
  const Features s = ExtractFeatures(a, plain), r = ExtractFeatures(a);
  ASSERT_EQ(s.size(), r.size());
  ASSERT_GT(s.size(), 10u);
  for (size_t i = 0; i < s.size(); ++i) {
    double l1 = 0, l2 = 0;
    for (int k = 0; k < 128; ++k) l1 += s.descriptor(i)[k];
    for (int k = 0; k < 128; ++k) {
      EXPECT_NEAR(r.descriptor(i)[k], std::sqrt(s.descriptor(i)[k] / l1), 1e-5);
      l2 += double(r.descriptor(i)[k]) * r.descriptor(i)[k];
    }
    EXPECT_NEAR(l2, 1.0, 1e-4);  // RootSIFT vectors are unit in L2
  }
}

Features Hand(std::vector<std::pair<float, float>> d) {
  Features f;
  f.dim = 2;
  for (auto [x, y] : d) {
    f.keypoints.emplace_back(x, y);
    f.descriptors.push_back(x);
    f.descriptors.push_back(y);
  }
  return f;
}

TEST(Features, MutualNearestNeighboursWithRatioTest) {
  // q0 -> r0 (clear); q1 -> r1 (clear); q2 is equidistant from r3 and r4 (fails the ratio test);
  // q3 also has r0 as its nearest, but r0's nearest is q0 (not mutual).
  const Features q = Hand({{0, 0}, {10, 0}, {5, 5}, {0.6f, 0}});
  const Features r = Hand({{0.1f, 0}, {10, 0.2f}, {20, 20}, {5, 5.1f}, {5, 4.9f}});
  const auto m = MatchFeatures(q, r, 0.8);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].query, 0);
  EXPECT_EQ(m[0].reference, 0);
  EXPECT_EQ(m[1].query, 1);
  EXPECT_EQ(m[1].reference, 1);
  EXPECT_THROW(MatchFeatures(q, r, 0), std::invalid_argument);
}

Image Depth(int w, int h, float left, float right) {
  Image d(w, h, 1, PixelType::F32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) d.at<float>(x, y, 0) = x < w / 2 ? left : right;
  return d;
}

TEST(Features, LiftingUsesTheRangeAlongTheRayAndRejectsDiscontinuities) {
  const Camera pano = Camera::Equirect(64, 32);
  const Pose ref = Pose::FromWorldFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Vec3::UnitY())), Vec3(1, 2, 3));
  const Image depth = Depth(64, 32, 3, 6);
  const Vec2 px(10.5, 12.5);
  const auto p = LiftReferencePoint(pano, ref, depth, px);
  ASSERT_TRUE(p);
  EXPECT_NEAR((*p - Vec3(1, 2, 3)).norm(), 3.0, 1e-12);  // range, not z-depth
  EXPECT_NEAR((ref.cam_from_world() * *p).normalized().dot(*pano.unproject(px)), 1.0, 1e-12);
  EXPECT_FALSE(LiftReferencePoint(pano, ref, depth, Vec2(31.5, 12.5)));  // next to the 3 -> 6 step
  EXPECT_TRUE(LiftReferencePoint(pano, ref, depth, Vec2(29.5, 12.5)));
  EXPECT_FALSE(LiftReferencePoint(pano, ref, depth, Vec2(0.5, 12.5)));   // the seam wraps to the 6 m side
  EXPECT_TRUE(LiftReferencePoint(pano, ref, Depth(64, 32, 3, 3), Vec2(0.5, 12.5)));
  EXPECT_FALSE(LiftReferencePoint(pano, ref, Depth(64, 32, 0, 0), px));  // no hit
  // A depth map at half the image's size is sampled at the scaled pixel.
  const auto q = LiftReferencePoint(Camera::Equirect(128, 64), ref, depth, Vec2(21, 25));
  ASSERT_TRUE(q);
  EXPECT_NEAR((*q - Vec3(1, 2, 3)).norm(), 3.0, 1e-12);
}

// End to end without images: reference keypoints on a 360° reference with a constant-range depth
// map are lifted, projected into a pinhole query at a known pose, paired, and the pose solved.
TEST(Features, CorrespondencesFromDepthGiveTheQueryPose) {
  const Camera pano = Camera::Equirect(2048, 1024);
  const Pose ref = Pose::FromWorldFromCam(Eigen::Quaterniond::Identity(), Vec3(0, 0, 0));
  Image depth(2048, 1024, 1, PixelType::F32);
  for (float& v : std::span(depth.ptr<float>(), size_t(2048 * 1024))) v = 8.0f;
  const Camera pin(640, 480, PinholeModel{400, 400, 320, 240});
  const Pose query = Pose::FromWorldFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3::UnitY())), Vec3(0.5, 0.2, -1));
  Features fq, fr;
  std::vector<Match> matches;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  while (fq.size() < 60) {
    const Vec2 rpx(u(rng) * 2048, u(rng) * 1024);
    const auto x = LiftReferencePoint(pano, ref, depth, rpx);
    ASSERT_TRUE(x);
    const auto qpx = pin.project(query.cam_from_world() * *x);
    if (!qpx || !pin.in_image(*qpx)) continue;
    matches.push_back({int(fq.size()), int(fr.size())});
    fq.keypoints.push_back(*qpx);
    fr.keypoints.push_back(rpx);
  }
  Correspondences2D3D c;
  EXPECT_EQ(AddCorrespondences(pin, fq, pano, ref, fr, depth, matches, c), 60u);
  const auto sol = SolveAbsolutePose(c.bearings_in_cam, c.points_in_world, {.threshold_deg = 0.01});
  ASSERT_TRUE(sol);
  const PoseError e = ComputePoseError(query, sol->cam_from_world);
  EXPECT_LT(e.translation_m, 1e-6);
  EXPECT_LT(e.rotation_deg, 1e-5);
}

}  // namespace
}  // namespace vircam
