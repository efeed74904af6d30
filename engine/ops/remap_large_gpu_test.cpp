// The largest input the device can bind, remapped whole: nothing is clipped. A 16384 x 8192
// RGBA8 panorama is 512 MiB, four times lavapipe's maxStorageBufferRange; vircam binds images
// as texel buffers (4 x maxTexelBufferElements bytes, 512 MiB on lavapipe).
#include <gtest/gtest.h>

#include "engine/ops/remap.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

class RemapLargeGpu : public testing::GpuTest {};

TEST_F(RemapLargeGpu, SixteenKPanoramaIsRemappedWhole) {
  const int w = 16384, h = 8192;
  if (uint64_t(w) * h > ctx().limits().maxTexelBufferElements) GTEST_SKIP() << "device binds less";
  Image pano(w, h, 4, PixelType::U8);
  // Each pixel encodes its own column and row, so a sample says exactly where it came from.
  auto* px = pano.ptr<uint32_t>();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      px[size_t(y) * w + x] = uint32_t(x & 0xff) | uint32_t(x >> 8) << 8 | uint32_t(y & 0xff) << 16 | uint32_t(y >> 8) << 24;
  Camera pano_cam(w, h, EquirectModel{});
  // Narrow views at the far corners of the buffer: the last rows (south pole), the last columns
  // (just left of the seam), and the first ones.
  Remapper remapper(ctx());
  Remapper::Input in{&pano, pano_cam};
  std::vector<Remapper::Job> jobs;
  Camera narrow(32, 32, PinholeModel{2000, 2000, 16, 16});
  for (auto ypr : {std::array{0.0, -89.9, 0.0}, {179.9, 0.0, 0.0}, {-179.9, 45.0, 0.0}, {0.0, 89.9, 0.0}})
    jobs.push_back({0, {narrow, RotationFromYawPitchRoll(ypr[0], ypr[1], ypr[2]), Interp::Nearest}});
  auto results = remapper.Run({&in, 1}, jobs);
  for (size_t j = 0; j < jobs.size(); ++j) {
    const RemapResult& r = results[j];
    for (int y = 0; y < 32; y += 7)
      for (int x = 0; x < 32; x += 7) {
        ASSERT_EQ(r.mask.at<uint8_t>(x, y, 0), 255);
        Vec2 want = *pano_cam.project(jobs[j].output.input_from_output * *narrow.unproject({x + 0.5, y + 0.5}));
        const uint8_t* p = &r.image.at<uint8_t>(x, y, 0);
        const int got_x = p[0] | p[1] << 8, got_y = p[2] | p[3] << 8;
        // Nearest: the pixel containing the sample position (float vs double: allow 1 pixel).
        const int dx = std::abs(got_x - int(std::floor(want.x())) % w);
        EXPECT_LE(std::min(dx, w - dx), 1) << j << " at " << x << "," << y;  // columns wrap
        EXPECT_LE(std::abs(got_y - std::min(int(std::floor(want.y())), h - 1)), 1) << j << " at " << x << "," << y;
      }
  }
}

}  // namespace
}  // namespace vircam
