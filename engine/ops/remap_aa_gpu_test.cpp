// The antialiased ("aa") and Lanczos-3 remaps on the GPU against the CPU reference, the GPU mip
// pyramid through them, resident inputs, and aa = bilinear where nothing is minified.
// Runs with validation on.
#include <gtest/gtest.h>

#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

using testing::RenderAnalytic;

// Deterministic noise: every neighbour differs, so a wrong tap, level or weight shows.
Image Noise(int w, int h, int channels, PixelType type, uint32_t seed) {
  Image img(w, h, channels, type);
  uint32_t state = seed;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < channels; ++k) {
        state = state * 1664525u + 1013904223u;
        double v = (state >> 8) / double(1 << 24);
        if (type == PixelType::U8) img.at<uint8_t>(x, y, k) = uint8_t(v * 255);
        if (type == PixelType::U16) img.at<uint16_t>(x, y, k) = uint16_t(v * 65535);
        if (type == PixelType::F32) img.at<float>(x, y, k) = float(v);
      }
  return img;
}

struct Stats {
  double max_abs = 0;
  double share_over = 0;  // of the pixels valid in both, those with a difference over `tol`
  size_t mask_mismatch = 0;
};

Stats Compare(const RemapResult& gpu, const RemapResult& cpu, double tol) {
  Stats s;
  size_t over = 0, n = 0;
  for (int y = 0; y < cpu.image.height; ++y)
    for (int x = 0; x < cpu.image.width; ++x) {
      bool g = gpu.mask.at<uint8_t>(x, y, 0) != 0, c = cpu.mask.at<uint8_t>(x, y, 0) != 0;
      s.mask_mismatch += g != c;
      if (!g || !c) continue;
      double d = 0;
      for (int k = 0; k < cpu.image.channels; ++k)
        d = std::max(d, double(std::abs(gpu.image.get(x, y, k) - cpu.image.get(x, y, k))));
      s.max_abs = std::max(s.max_abs, d);
      over += d > tol;
      ++n;
    }
  s.share_over = n ? double(over) / double(n) : 0;
  return s;
}

class RemapAaGpu : public testing::GpuTest {};

// Every format through "aa": the GPU's pyramid and probes against MipLevels + the CPU probes.
// On noise, a float-vs-double difference in the footprint can change a probe count or shift a
// probe (the filter is continuous in the footprint only up to those steps), so a few pixels may
// differ more; the bulk must agree to rounding.
TEST_F(RemapAaGpu, AaMatchesCpuReferenceOnNoiseForEveryFormat) {
  Remapper remapper(ctx());
  Camera pano(256, 128, EquirectModel{});
  // ~3x and ~6x minification at the centre, more toward the poles; one rotation across a pole.
  const Camera outs[] = {Camera(40, 32, PinholeModel{13, 13, 20, 16}),
                         Camera(48, 40, DoubleSphereModel{8, 8, 24, 20, -0.18, 0.59}, 195.0)};
  struct Case { PixelType type; int channels; double tol; };
  // (Each format is a pipeline pair to compile; these cover every load and store path's kind.)
  const Case cases[] = {{PixelType::U8, 1, 1}, {PixelType::U8, 3, 1}, {PixelType::U16, 3, 65535 * 0.002},
                        {PixelType::F32, 4, 0.002}};
  for (const Case& c : cases) {
    Image img = Noise(pano.width(), pano.height(), c.channels, c.type, 777);
    for (const Camera& oc : outs)
      for (const Mat3& r : {RotationFromYawPitchRoll(30, 20, 0), RotationFromYawPitchRoll(175, 80, 10)}) {
        RemapOutput out{oc, r, Interp::Aa};
        Stats s = Compare(remapper.Run(img, pano, out), RemapCpu(img, pano, out), c.tol);
        EXPECT_LE(s.share_over, 0.02) << PixelTypeName(c.type) << " x" << c.channels << " " << oc.Describe();
        EXPECT_LE(s.mask_mismatch, 2u);
      }
  }
}

// On a smooth input the filter's steps do not matter: every pixel agrees to 1 level (8-bit).
TEST_F(RemapAaGpu, AaMatchesCpuReferenceOnSmoothInputEverywhere) {
  Remapper remapper(ctx());
  Camera pano(512, 256, EquirectModel{});
  Image img = RenderAnalytic(pano, 3, PixelType::U8);
  const auto small = testing::SmallCameras(1);
  for (const Camera& cam : {small[0], small[1], small[3], small[8]})
    for (const Mat3& r : {RotationFromYawPitchRoll(0, 0, 0), RotationFromYawPitchRoll(-120, 88, 30)}) {
      RemapOutput out{cam, r, Interp::Aa};
      Stats s = Compare(remapper.Run(img, pano, out), RemapCpu(img, pano, out), 1.0);
      EXPECT_LE(s.max_abs, 1.0) << cam.Describe();
      EXPECT_LE(s.mask_mismatch, size_t(cam.width() * cam.height() / 100)) << cam.Describe();
    }
}

// A non-equirect input (a fisheye image read by a pinhole): clamped borders on every level.
TEST_F(RemapAaGpu, AaOfAFisheyeInputMatchesCpuReference) {
  Remapper remapper(ctx());
  Camera fish(128, 96, DoubleSphereModel{40, 40, 64, 48, -0.18, 0.59}, 195.0);
  Image img = Noise(fish.width(), fish.height(), 3, PixelType::U8, 99);
  RemapOutput out{Camera(32, 24, PinholeModel{9, 9, 16, 12}), RotationFromYawPitchRoll(10, -5, 0), Interp::Aa};
  Stats s = Compare(remapper.Run(img, fish, out), RemapCpu(img, fish, out), 1.0);
  EXPECT_LE(s.share_over, 0.02);
  EXPECT_LE(s.mask_mismatch, 2u);
}

TEST_F(RemapAaGpu, Lanczos3MatchesCpuReference) {
  Remapper remapper(ctx());
  Camera pano(128, 64, EquirectModel{});
  for (PixelType t : {PixelType::U8, PixelType::F32}) {
    Image img = Noise(pano.width(), pano.height(), 3, t, 5);
    RemapOutput out{Camera(56, 48, DoubleSphereModel{17, 17, 28, 24, -0.18, 0.59}, 195.0),
                    RotationFromYawPitchRoll(170, -40, 15), Interp::Lanczos3};
    Stats s = Compare(remapper.Run(img, pano, out), RemapCpu(img, pano, out), t == PixelType::U8 ? 1.0 : 2e-3);
    EXPECT_EQ(s.share_over, 0.0) << PixelTypeName(t) << " max " << s.max_abs;
    EXPECT_LE(s.mask_mismatch, 2u);
  }
}

// Where the output magnifies (every footprint under one input pixel), "aa" is one bilinear probe
// of level 0: the same bytes as bilinear.
TEST_F(RemapAaGpu, AaEqualsBilinearWithoutMinification) {
  Remapper remapper(ctx());
  Camera pano(256, 128, EquirectModel{});
  Image img = Noise(pano.width(), pano.height(), 3, PixelType::U8, 3);
  Camera zoom(40, 30, PinholeModel{120, 120, 20, 15});  // 0.48 deg/px vs the panorama's 1.4
  for (double pitch : {0.0, 60.0}) {
    const Mat3 r = RotationFromYawPitchRoll(77, pitch, 0);
    RemapResult aa = remapper.Run(img, pano, {zoom, r, Interp::Aa});
    RemapResult bl = remapper.Run(img, pano, {zoom, r, Interp::Bilinear});
    EXPECT_EQ(aa.image.data, bl.image.data) << "pitch " << pitch;
  }
}

// A resident input builds its pyramid once and gives the same bytes as an input uploaded by Run;
// a batch mixing aa and bilinear jobs on one input gives each job's own result.
TEST_F(RemapAaGpu, ResidentInputAndMixedBatch) {
  Remapper remapper(ctx());
  Camera pano(256, 128, EquirectModel{});
  Image img = Noise(pano.width(), pano.height(), 3, PixelType::U8, 11);
  Remapper::ResidentImage resident = remapper.Upload(img);
  Camera oc(40, 32, PinholeModel{13, 13, 20, 16});
  RemapOutput aa{oc, RotationFromYawPitchRoll(-30, 45, 0), Interp::Aa};
  RemapOutput bl{oc, RotationFromYawPitchRoll(-30, 45, 0), Interp::Bilinear};
  RemapResult direct = remapper.Run(img, pano, aa);
  std::vector<Remapper::Input> inputs = {{nullptr, pano, &resident}};
  std::vector<Remapper::Job> jobs = {{0, aa}, {0, bl}, {0, aa}};
  for (int round = 0; round < 2; ++round) {
    auto results = remapper.Run(inputs, jobs);
    EXPECT_EQ(results[0].image.data, direct.image.data);
    EXPECT_EQ(results[2].image.data, direct.image.data);
    EXPECT_EQ(results[1].image.data, remapper.Run(img, pano, bl).image.data);
  }
}

// A pyramid over the texel-buffer limit (RemapperOptions::max_pyramid_texels, here set just
// below the pyramid's size, as a 16384 x 8192 RGB8 panorama's is on lavapipe) is split: level 0
// read from the input's buffer, levels 1.. from a second one. Every format gives the bytes of
// the unsplit pyramid, across the seam and a pole, for a strong and a mild minification.
TEST_F(RemapAaGpu, SplitPyramidGivesTheSameBytes) {
  Camera pano(256, 128, EquirectModel{});
  const Camera outs[] = {Camera(40, 32, PinholeModel{13, 13, 20, 16}), Camera(96, 64, PinholeModel{60, 60, 48, 32})};
  struct Case { PixelType type; int channels; };
  const Case cases[] = {{PixelType::U8, 1}, {PixelType::U8, 3}, {PixelType::U16, 3}, {PixelType::F32, 4}};
  Remapper whole(ctx());
  // The level-0 words of each format, + 1: the pyramid (4/3 of that) no longer fits, its levels 1.. do.
  for (const Case& c : cases) {
    const uint64_t pixels = uint64_t(pano.width()) * pano.height();
    const uint64_t level0_words = c.type == PixelType::U8 && c.channels == 3 ? pixels : pixels * c.channels * (c.type == PixelType::U8 ? 1 : c.type == PixelType::U16 ? 2 : 4) / 4;
    Remapper split(ctx(), RemapperOptions{.max_pyramid_texels = level0_words + 1});
    const Image img = Noise(pano.width(), pano.height(), c.channels, c.type, 99);
    for (const Camera& oc : outs)
      for (const Mat3& r : {RotationFromYawPitchRoll(178, 10, 0), RotationFromYawPitchRoll(-60, 85, 20)}) {
        const RemapOutput out{oc, r, Interp::Aa};
        const RemapResult a = whole.Run(img, pano, out), b = split.Run(img, pano, out);
        EXPECT_EQ(a.image.data, b.image.data) << PixelTypeName(c.type) << " x" << c.channels << " " << oc.Describe();
        EXPECT_EQ(a.mask.data, b.mask.data);
      }
  }
  // Too small for even levels 1..: refused, naming the pyramid.
  Remapper tiny(ctx(), RemapperOptions{.max_pyramid_texels = 1000});
  const Image img = Noise(pano.width(), pano.height(), 3, PixelType::U8, 1);
  try {
    tiny.Run(img, pano, RemapOutput{outs[0], Mat3::Identity(), Interp::Aa});
    ADD_FAILURE() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("the mip pyramid of input image 256x128x3 uint8 (interp aa: levels 1.., 1/3 of the image)"),
              std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vircam
