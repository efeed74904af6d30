// Cube maps through the GPU remap: equirect -> cube (both layouts) against the CPU reference;
// a cube map of the analytic function back to an equirect against the function itself (taps stay
// in their face: a tap from the neighbouring tile of the layout would show at every face edge);
// aa from a cube input against the CPU reference.
#include <gtest/gtest.h>

#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

using testing::Analytic;
using testing::RenderAnalytic;

double MaxDiff(const RemapResult& a, const RemapResult& b, size_t* mask_mismatch) {
  double worst = 0;
  *mask_mismatch = 0;
  for (int y = 0; y < a.image.height; ++y)
    for (int x = 0; x < a.image.width; ++x) {
      const bool ma = a.mask.at<uint8_t>(x, y, 0) != 0, mb = b.mask.at<uint8_t>(x, y, 0) != 0;
      *mask_mismatch += ma != mb;
      if (!ma || !mb) continue;
      for (int c = 0; c < a.image.channels; ++c)
        worst = std::max(worst, double(std::abs(a.image.get(x, y, c) - b.image.get(x, y, c))));
    }
  return worst;
}

class RemapCubeGpu : public testing::GpuTest {};

TEST_F(RemapCubeGpu, EquirectToCubeMatchesCpuReference) {
  Remapper remapper(ctx());
  const Camera pano(256, 128, EquirectModel{});
  const Image img = RenderAnalytic(pano, 3, PixelType::U8);
  for (const Camera& cube : {Camera(6 * 24, 24, CubeModel{}), Camera(4 * 24, 3 * 24, CubeModel{CubeLayout::Dice})})
    for (Interp interp : {Interp::Bilinear, Interp::Aa}) {
      RemapOutput out{cube, RotationFromYawPitchRoll(25, -10, 5), interp};
      size_t mismatch = 0;
      EXPECT_LE(MaxDiff(remapper.Run(img, pano, out), RemapCpu(img, pano, out), &mismatch), 1.0) << cube.Describe();
      EXPECT_EQ(mismatch, 0u);
    }
}

TEST_F(RemapCubeGpu, CubeToEquirectMatchesTheFunction) {
  Remapper remapper(ctx());
  for (const Camera& cube : {Camera(6 * 64, 64, CubeModel{}), Camera(4 * 64, 3 * 64, CubeModel{CubeLayout::Dice})}) {
    const Image img = RenderAnalytic(cube, 3, PixelType::U8);
    const Camera pano(256, 128, EquirectModel{});
    RemapOutput out{pano, Mat3::Identity(), Interp::Bilinear};
    RemapResult r = remapper.Run(img, cube, out);
    double worst = 0;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 256; ++x) {
        ASSERT_EQ(r.mask.at<uint8_t>(x, y, 0), 255);
        auto want = Analytic(*pano.unproject({x + 0.5, y + 0.5}), 255.0);
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(r.image.get(x, y, c) - want[c]));
      }
    // 8-bit rounding of input and output, plus bilinear's error on a smooth function: ~1.5 levels;
    // a tap from the wrong tile would be tens of levels.
    EXPECT_LE(worst, 2.0) << cube.Describe();
    size_t mismatch = 0;
    EXPECT_LE(MaxDiff(r, RemapCpu(img, cube, out), &mismatch), 1.0);
    EXPECT_EQ(mismatch, 0u);
  }
}

TEST_F(RemapCubeGpu, AaFromACubeMatchesCpuReference) {
  Remapper remapper(ctx());
  const Camera cube(4 * 64, 3 * 64, CubeModel{CubeLayout::Dice});
  const Image img = RenderAnalytic(cube, 3, PixelType::U8);
  RemapOutput out{Camera(40, 30, PinholeModel{10, 10, 20, 15}), RotationFromYawPitchRoll(40, 30, 0), Interp::Aa};
  size_t mismatch = 0;
  EXPECT_LE(MaxDiff(remapper.Run(img, cube, out), RemapCpu(img, cube, out), &mismatch), 1.0);
  EXPECT_EQ(mismatch, 0u);
}

}  // namespace
}  // namespace vircam
