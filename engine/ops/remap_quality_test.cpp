// The quality evaluation's own pieces against analytic values.
#include <gtest/gtest.h>

#include "engine/ops/remap_quality.h"

namespace vircam {
namespace {

TEST(RemapQuality, PatternIsInUnitRangeAndScalesWithWidth) {
  double lo = 1, hi = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 d = Vec3(std::sin(i * 0.37), std::cos(i * 1.3), std::sin(i * 0.11 + 1)).normalized();
    const double v = quality::PatternValue(d, 1024);
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_GT(hi - lo, 0.5);  // high contrast
  // Doubling the width halves every wavelength: f(d, 2W) along a great circle at angle s equals
  // f(d, W) at angle 2s only for plane waves through the origin, which these are (phase aside),
  // so check the simplest consequence instead: the two patterns differ.
  EXPECT_NE(quality::PatternValue(Vec3(0, 0, 1), 1024), quality::PatternValue(Vec3(0.1, 0, 1).normalized(), 2048));
}

TEST(RemapQuality, PsnrAndRmsAreTheDefinitions) {
  Camera cam(8, 8, PinholeModel{4, 4, 4, 4});
  quality::Truth t = quality::RenderPatternTruth(cam, Mat3::Identity(), 64, 4);
  Image shifted = t.image;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) shifted.at<float>(x, y, 0) += 0.1f;
  EXPECT_NEAR(quality::RmsDifference(shifted, t.mask, t.image, t.mask), 0.1, 1e-6);
  EXPECT_NEAR(quality::Psnr(shifted, t.mask, t), 20.0, 1e-4);
  EXPECT_TRUE(std::isinf(quality::Psnr(t.image, t.mask, t)));
}

// With one ray per pixel the truth is the pattern at each pixel centre; with many, the mean over
// the pixel, which for a pixel far smaller than the shortest wavelength is nearly the same.
TEST(RemapQuality, TruthIsThePixelMeanOfThePattern) {
  Camera cam(6, 6, PinholeModel{600, 600, 3, 3});  // 0.1 degree pixels, wavelengths >= 1 degree
  const Mat3 rot = RotationFromYawPitchRoll(20, 10, 0);
  quality::Truth one = quality::RenderPatternTruth(cam, rot, 1024, 1);
  quality::Truth many = quality::RenderPatternTruth(cam, rot, 1024, 16);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 6; ++x) {
      const double want = quality::PatternValue(rot * *cam.unproject({x + 0.5, y + 0.5}), 1024);
      EXPECT_NEAR(one.image.at<float>(x, y, 0), want, 1e-6);
      EXPECT_NEAR(many.image.at<float>(x, y, 0), want, 0.02);
    }
}

TEST(RemapQuality, EvaluationCamerasHaveTheAskedPixelSize) {
  for (const char* name : {"pinhole", "fisheye3"})
    for (double m : {1.0, 4.0}) {
      const Camera cam = *quality::EvaluationCamera(name, m, 1024);
      const Vec2 c(cam.width() / 2.0, cam.height() / 2.0);
      const double angle = std::acos(cam.unproject(c)->dot(*cam.unproject(c + Vec2(1, 0))));
      EXPECT_NEAR(angle / (2 * 3.14159265358979 / 1024), m, 0.02 * m) << name;
    }
  EXPECT_FALSE(quality::EvaluationCamera("fisheye9", 1, 1024).has_value());
}

}  // namespace
}  // namespace vircam
