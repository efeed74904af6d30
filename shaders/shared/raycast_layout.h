// GPU layout of one ray-casting job (shaders/raycast.comp, engine/ops/raycast.cpp): one camera at
// one pose. 16-byte groups of scalars only, so std140 and C++ agree; pinned by static_assert in
// engine/ops/raycast.cpp.
#ifndef VIRCAM_RAYCAST_LAYOUT_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_RAYCAST_LAYOUT_GLSL_GUARD
#endif

#define RAYCAST_RANGE 0  // depth = distance along the unit ray
#define RAYCAST_Z 1      // depth = z in the camera frame

// One 8 x 8 tile of pixels per workgroup, one 4 x 2 block of it (a packet of rays from the camera
// centre, shaders/bvh_traverse.glsl) per invocation: neighbouring rays take nearly the same path
// through the BVH, so a packet's rays share most of their node steps, and the 8 invocations (one
// SIMD group on lavapipe with AVX2) stay together. Measured in docs/performance.md, "Fifth round".
#define RAYCAST_TILE_X 8
#define RAYCAST_TILE_Y 8
#define RAYCAST_PACKET_X 4
#define RAYCAST_PACKET_Y 2
#define RAYCAST_INVOCATIONS (RAYCAST_TILE_X * RAYCAST_TILE_Y / (RAYCAST_PACKET_X * RAYCAST_PACKET_Y))

struct RaycastParams {
  CameraParams cam;
  // world_from_cam: rotation rows (padded with the camera centre in the world), so a pixel's ray
  // is (r0 . ray, r1 . ray, r2 . ray) from (cx, cy, cz).
  real r00, r01, r02, cx;
  real r10, r11, r12, cy;
  real r20, r21, r22, cz;
  real t_min;          // hits nearer than this are ignored (metres along the ray)
  real t_max;          // and farther than this
  uint32_t tile_row_stride;  // tile_order.h (the BVH's chunking is specialization constants)
  uint32_t pad1;
};

#endif
