#include "engine/gpu/pipeline.h"

#include <gtest/gtest.h>

#include <vector>

#include "engine/core/shared_math.h"

namespace vircam::gpu {
namespace {

// shaders/shared/tile_order.h with SpreadStride: a permutation of the tile rows, whose two halves
// (what lavapipe's two threads get of a dispatch) each cover top and bottom of the image alike.
TEST(SpreadStride, RowOrderIsAPermutationSpreadOverTheImage) {
  for (uint32_t rows = 1; rows < 3000; ++rows) {
    const uint32_t stride = SpreadStride(rows);
    ASSERT_LT(stride, std::max(rows, 2u)) << rows;
    std::vector<int> seen(rows, 0);
    for (uint32_t g = 0; g < rows; ++g) ++seen[shared::f32::spread_tile_row(g, stride, rows)];
    for (uint32_t r = 0; r < rows; ++r) ASSERT_EQ(seen[r], 1) << "rows " << rows << " stride " << stride << " row " << r;
    if (rows < 16) continue;
    for (uint32_t half = 0; half < 2; ++half) {
      int top = 0, n = 0;
      for (uint32_t g = half * rows / 2; g < (half + 1) * rows / 2; ++g, ++n)
        top += shared::f32::spread_tile_row(g, stride, rows) < rows / 2.0 ? 1 : 0;
      EXPECT_NEAR(double(top) / n, 0.5, 0.2) << "rows " << rows << " half " << half;
    }
  }
}

// packet_first_pixel (tile_order.h): the packets of a dispatch's invocations cover every pixel of
// the image's tiles once, each within its workgroup's tile, for the kernels' packet shapes.
TEST(PacketFirstPixel, PacketsCoverEveryPixelOnce) {
  struct Shape {
    uint32_t tile_x, tile_y, packet_x, packet_y;
  };
  for (const Shape s : {Shape{8, 8, 4, 2}, Shape{8, 8, 2, 2}, Shape{8, 8, 1, 1}, Shape{8, 8, 8, 1}, Shape{16, 8, 4, 4}}) {
    const uint32_t groups_x = 5, groups_y = 7, w = groups_x * s.tile_x, h = groups_y * s.tile_y;
    const uint32_t stride = SpreadStride(groups_y);
    const uint32_t invocations = s.tile_x * s.tile_y / (s.packet_x * s.packet_y);
    std::vector<int> seen(size_t(w) * h, 0);
    for (uint32_t gy = 0; gy < groups_y; ++gy)
      for (uint32_t gx = 0; gx < groups_x; ++gx)
        for (uint32_t k = 0; k < invocations; ++k) {
          uint32_t x = 0, y = 0;
          shared::f32::packet_first_pixel(gx, gy, k, stride, groups_y, s.tile_x, s.tile_y, s.packet_x, s.packet_y, x, y);
          const uint32_t tile_row = shared::f32::spread_tile_row(gy, stride, groups_y);
          for (uint32_t py = 0; py < s.packet_y; ++py)
            for (uint32_t px = 0; px < s.packet_x; ++px) {
              ASSERT_EQ((x + px) / s.tile_x, gx);
              ASSERT_EQ((y + py) / s.tile_y, tile_row);
              ++seen[size_t(y + py) * w + x + px];
            }
        }
    for (size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 1) << "pixel " << i << " packet " << s.packet_x << "x" << s.packet_y;
  }
}

}  // namespace
}  // namespace vircam::gpu
