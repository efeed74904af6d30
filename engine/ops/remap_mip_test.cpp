// The CPU mip pyramid and the Lanczos-3 / aa options of the CPU reference, against analytic values.
#include <gtest/gtest.h>

#include "engine/ops/remap.h"

namespace vircam {
namespace {

TEST(MipLevels, CountHalvesWhileBothSidesAreEven) {
  EXPECT_EQ(MipLevelCount(4096, 2048), 12);  // ... 2x1: 1 is odd
  EXPECT_EQ(MipLevelCount(6144, 3072), 11);  // ... 6x3
  EXPECT_EQ(MipLevelCount(1280, 1024), 9);   // ... 5x4
  EXPECT_EQ(MipLevelCount(101, 50), 1);
  EXPECT_EQ(MipLevelCount(65536, 65536), 16);  // capped
}

TEST(MipLevels, BoxAverageRoundedToNearest) {
  Image im(4, 2, 1, PixelType::U8);
  const uint8_t v[8] = {0, 1, 10, 20, 1, 0, 30, 41};
  for (int i = 0; i < 8; ++i) im.at<uint8_t>(i % 4, i / 4, 0) = v[i];
  auto levels = MipLevels(im);
  ASSERT_EQ(levels.size(), 2u);
  EXPECT_EQ(levels[0].data, im.data);
  EXPECT_EQ(levels[1].width, 2);
  EXPECT_EQ(levels[1].height, 1);
  EXPECT_EQ(levels[1].at<uint8_t>(0, 0, 0), 1);   // 2 / 4 = 0.5 -> 1
  EXPECT_EQ(levels[1].at<uint8_t>(1, 0, 0), 25);  // 101 / 4 = 25.25

  Image f(8, 8, 2, PixelType::F32);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) f.at<float>(x, y, 0) = float(x), f.at<float>(x, y, 1) = 3.0f;
  auto fl = MipLevels(f);
  ASSERT_EQ(fl.size(), 4u);
  EXPECT_FLOAT_EQ(fl[1].at<float>(1, 2, 0), 2.5f);  // mean of columns 2, 3
  EXPECT_FLOAT_EQ(fl[3].at<float>(0, 0, 0), 3.5f);
  EXPECT_FLOAT_EQ(fl[3].at<float>(0, 0, 1), 3.0f);
}

TEST(InterpNames, RoundTrip) {
  for (std::string_view n : InterpNames()) {
    auto i = InterpFromName(n);
    ASSERT_TRUE(i.has_value()) << n;
    EXPECT_EQ(InterpName(*i), n);
  }
  EXPECT_FALSE(InterpFromName("trilinear").has_value());
}

// A constant panorama stays constant through every filter, at any minification and across the
// poles (weights sum to 1, the pyramid of a constant is constant).
TEST(RemapCpuFilters, ConstantStaysConstant) {
  Camera pano(64, 32, EquirectModel{});
  Image img(64, 32, 1, PixelType::F32);
  for (size_t i = 0; i < size_t(64 * 32); ++i) img.ptr<float>()[i] = 0.625f;
  for (Interp interp : {Interp::Aa, Interp::Lanczos3})
    for (double pitch : {0.0, 90.0}) {
      RemapOutput out{Camera(16, 16, PinholeModel{3, 3, 8, 8}), RotationFromYawPitchRoll(10, pitch, 0), interp};
      RemapResult r = RemapCpu(img, pano, out);
      for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) EXPECT_NEAR(r.image.at<float>(x, y, 0), 0.625, 1e-6) << InterpName(interp);
    }
}

}  // namespace
}  // namespace vircam
