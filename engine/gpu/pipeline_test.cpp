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

}  // namespace
}  // namespace vircam::gpu
