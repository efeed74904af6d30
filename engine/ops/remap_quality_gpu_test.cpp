// The antialiasing goal (issue 5), asserted on tiny sizes: against the analytic ground truth of
// engine/ops/remap_quality.h (the pattern integrated over each output pixel by 16 x 16 rays), on
// a 512 x 256 pattern panorama, the GPU's "aa" crops at 4x minification reach >= 35 dB PSNR and
// >= 6 dB above bilinear (pinhole and fisheye3; at the equator, 60 degrees up and at the pole),
// lose <= 0.5 dB to bilinear without minification, and change less between rotations 0.05
// degrees apart. tools/bench/aa_quality.cpp prints the full table (docs/performance.md).
#include <gtest/gtest.h>

#include "engine/ops/remap.h"
#include "engine/ops/remap_quality.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

constexpr int kWidth = 512;

class RemapQualityGpu : public testing::GpuTest {
 protected:
  void SetUp() override {
    testing::GpuTest::SetUp();
    if (pano_.empty()) pano_ = quality::RenderPatternPanorama(kWidth, 4);
  }
  // PSNR of bilinear and aa for one crop.
  std::pair<double, double> Psnrs(Remapper& remapper, const Camera& cam, const Mat3& rot) {
    const Camera pano_cam = Camera::Equirect(kWidth, kWidth / 2);
    const quality::Truth truth = quality::RenderPatternTruth(cam, rot, kWidth, 16);
    RemapResult bl = remapper.Run(pano_, pano_cam, {cam, rot, Interp::Bilinear});
    RemapResult aa = remapper.Run(pano_, pano_cam, {cam, rot, Interp::Aa});
    return {quality::Psnr(bl.image, bl.mask, truth), quality::Psnr(aa.image, aa.mask, truth)};
  }
  static Image pano_;
};
Image RemapQualityGpu::pano_;

const double kViews[][3] = {{30, 0, 0}, {-100, 60, 0}, {10, 90, 0}};  // equator, 60 up, pole

TEST_F(RemapQualityGpu, AaAtFourTimesMinificationMeetsTheGoal) {
  Remapper remapper(ctx());
  for (const char* name : {"pinhole", "fisheye3"})
    for (const auto& v : kViews) {
      const Camera cam = *quality::EvaluationCamera(name, 4, kWidth);
      auto [bilinear, aa] = Psnrs(remapper, cam, RotationFromYawPitchRoll(v[0], v[1], v[2]));
      EXPECT_GE(aa, 35.0) << name << " pitch " << v[1];
      EXPECT_GE(aa - bilinear, 6.0) << name << " pitch " << v[1] << ": bilinear " << bilinear << " dB";
    }
}

TEST_F(RemapQualityGpu, AaLosesNothingWithoutMinification) {
  Remapper remapper(ctx());
  for (const auto& v : kViews) {
    auto [bilinear, aa] = Psnrs(remapper, *quality::EvaluationCamera("pinhole", 1, kWidth),
                                RotationFromYawPitchRoll(v[0], v[1], v[2]));
    EXPECT_GE(aa, bilinear - 0.5) << "pitch " << v[1];
  }
}

// Crops 0.05 degrees of yaw apart: the RMS change of aa is under 60% of bilinear's (measured:
// 42%, as little as the truth's own change).
TEST_F(RemapQualityGpu, AaIsStableUnderSmallRotations) {
  Remapper remapper(ctx());
  const Camera pano_cam = Camera::Equirect(kWidth, kWidth / 2);
  const Camera cam = *quality::EvaluationCamera("pinhole", 4, kWidth);
  std::vector<Remapper::Job> jobs;
  for (int k = 0; k < 4; ++k)
    for (Interp i : {Interp::Bilinear, Interp::Aa}) jobs.push_back({0, {cam, RotationFromYawPitchRoll(30 + 0.05 * k, 0, 0), i}});
  Remapper::Input in{&pano_, pano_cam};
  auto r = remapper.Run({&in, 1}, jobs);
  double bilinear = 0, aa = 0;
  for (int k = 0; k < 3; ++k) {
    bilinear += quality::RmsDifference(r[2 * k].image, r[2 * k].mask, r[2 * k + 2].image, r[2 * k + 2].mask);
    aa += quality::RmsDifference(r[2 * k + 1].image, r[2 * k + 1].mask, r[2 * k + 3].image, r[2 * k + 3].mask);
  }
  EXPECT_GT(bilinear, 0.0);
  EXPECT_LE(aa, 0.6 * bilinear);
}

}  // namespace
}  // namespace vircam
