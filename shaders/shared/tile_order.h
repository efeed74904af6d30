// Which pixels a workgroup and an invocation of a per-pixel ray kernel cover (shaders/raycast.comp,
// shaders/render.comp): workgroup row g covers tile row g * stride mod rows, with the stride from
// SpreadStride (engine/gpu/pipeline.h), coprime with rows, so the map is a permutation of
// [0, rows) that spreads any run of consecutive workgroup rows over the whole image.
// Why: lavapipe's compute thread pool hands each thread one contiguous block of a dispatch's
// workgroups (llvmpipe's lp_cs_tpool splits the iterations into iter_per_thread blocks), and rays
// cost unevenly by image row (an empty ceiling against a cluttered floor): with blocks of whole
// rows, 1.54 of 2 cores were busy on average, with the spread 1.91 (docs/performance.md, "Fourth
// round"). GPUs schedule workgroups dynamically; for them the map changes only the order.
#ifndef VIRCAM_TILE_ORDER_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_TILE_ORDER_GLSL_GUARD
#endif

VC_INLINE uint32_t spread_tile_row(uint32_t group_row, uint32_t stride, uint32_t rows) {
  return (group_row * stride) % rows;  // group_row, stride < rows <= 65535: no overflow
}

// The first pixel (x, y) of invocation k's packet of packet_x x packet_y pixels, in workgroup
// (gx, gy) of a dispatch of tile_x x tile_y tiles, tile rows spread as above: a workgroup's
// invocations cover its tile in packets, row by row (tile sizes multiples of the packet's).
VC_INLINE void packet_first_pixel(uint32_t gx, uint32_t gy, uint32_t k, uint32_t stride, uint32_t rows, uint32_t tile_x,
                                  uint32_t tile_y, uint32_t packet_x, uint32_t packet_y, VC_OUT(uint32_t) x,
                                  VC_OUT(uint32_t) y) {
  uint32_t per_row = tile_x / packet_x;
  x = gx * tile_x + (k % per_row) * packet_x;
  y = spread_tile_row(gy, stride, rows) * tile_y + (k / per_row) * packet_y;
}

#endif
