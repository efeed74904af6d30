#include "host/views/query_sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace vircam {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

TEST(QuerySampling, APureFunctionOfSeedKeyAndIndex) {
  const RotationDistribution d;
  EXPECT_EQ(SampleRotation(7, "pinhole/daytime_360_0/00001", 3, d), SampleRotation(7, "pinhole/daytime_360_0/00001", 3, d));
  EXPECT_NE(SampleRotation(8, "pinhole/daytime_360_0/00001", 3, d), SampleRotation(7, "pinhole/daytime_360_0/00001", 3, d));
  EXPECT_NE(SampleRotation(7, "pinhole/daytime_360_0/00002", 3, d), SampleRotation(7, "pinhole/daytime_360_0/00001", 3, d));
  EXPECT_NE(SampleRotation(7, "pinhole/daytime_360_0/00001", 4, d), SampleRotation(7, "pinhole/daytime_360_0/00001", 3, d));
  double sum = 0;
  for (uint64_t j = 0; j < 10000; ++j) {
    const double u = SampleUniform(1, "k", j, 0);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 10000, 0.5, 0.01);  // 5 sigma of the mean of 10000 uniforms is 0.0144
}

// The forward axis of frame_from_crop = Ry(yaw) Rx(pitch) Rz(roll) has yaw = atan2(x, z) and
// pitch = asin(-y) (up is -y), whatever the roll.
TEST(QuerySampling, YawPitchRollRangesAreUniform) {
  RotationDistribution d;
  d.pitch_min = -20, d.pitch_max = 40, d.roll_min = -5, d.roll_max = 5;
  const int n = 4000;
  int yaw_quarter[4] = {0, 0, 0, 0}, pitch_quarter[4] = {0, 0, 0, 0};
  for (int j = 0; j < n; ++j) {
    const Mat3 r = SampleRotation(42, "fisheye1/nighttime_360_1/a", uint64_t(j), d);
    ASSERT_NEAR((r.transpose() * r - Mat3::Identity()).norm(), 0, 1e-12);
    const Eigen::Vector3d f = r.col(2);
    const double yaw = std::atan2(f.x(), f.z()) * kDeg, pitch = std::asin(-f.y()) * kDeg;
    ASSERT_GE(pitch, -20 - 1e-9);
    ASSERT_LE(pitch, 40 + 1e-9);
    yaw_quarter[std::clamp(int((yaw + 180) / 90), 0, 3)]++;
    pitch_quarter[std::clamp(int((pitch + 20) / 15), 0, 3)]++;
    // Roll: the crop's x axis leaves the horizontal plane by at most the roll range (plus what pitch adds: none
    // for x, since Rx keeps x), so |asin(x.y)| <= 5 deg.
    ASSERT_LE(std::abs(std::asin(r(1, 0))) * kDeg, 5 + 1e-9);
  }
  // Each quarter holds n/4 = 1000 within 5 sigma (sigma = sqrt(n p (1-p)) = 27.4).
  for (int q = 0; q < 4; ++q) {
    EXPECT_NEAR(yaw_quarter[q], n / 4, 137) << q;
    EXPECT_NEAR(pitch_quarter[q], n / 4, 137) << q;
  }
}

TEST(QuerySampling, SO3IsUniform) {
  RotationDistribution d;
  d.kind = RotationDistribution::Kind::SO3;
  const int n = 6000;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double z2 = 0, trace = 0;
  for (int j = 0; j < n; ++j) {
    const Mat3 r = SampleRotation(3, "k", uint64_t(j), d);
    ASSERT_NEAR(r.determinant(), 1, 1e-12);
    mean += r.col(2);
    z2 += r(2, 2) * r(2, 2);
    trace += r.trace();
  }
  // Under the Haar measure every column is uniform on the sphere (mean 0, E[z^2] = 1/3) and
  // E[trace] = 0 (the trace 1 + 2 cos(theta) with theta's density (1 - cos theta) / pi).
  EXPECT_LT((mean / n).norm(), 0.04);
  EXPECT_NEAR(z2 / n, 1.0 / 3, 0.02);
  EXPECT_NEAR(trace / n, 0, 0.05);
}

TEST(QuerySampling, ChecksRanges) {
  RotationDistribution d;
  d.pitch_min = 10, d.pitch_max = 5;
  EXPECT_THROW(d.Check(), std::invalid_argument);
  d = {};
  d.pitch_max = 95;
  EXPECT_THROW(d.Check(), std::invalid_argument);
  d = {};
  d.roll_min = 3, d.roll_max = 1;
  EXPECT_THROW(d.Check(), std::invalid_argument);
  EXPECT_NO_THROW(RotationDistribution{}.Check());
  EXPECT_EQ(RotationDistribution{}.Describe(), "yaw U[-180,180) pitch U[-30,30] roll U[-10,10]");
}

}  // namespace
}  // namespace vircam
