// GPU layout of one rendering job (shaders/render.comp, engine/ops/render.cpp): one camera at one
// pose with the lighting of one Run. 16-byte groups of scalars only, so std140 and C++ agree;
// pinned by static_assert in engine/ops/render.cpp. The scene arrays' layout is written at the top
// of render.comp and of engine/ops/render.cpp (Flatten).
#ifndef VIRCAM_RENDER_LAYOUT_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_RENDER_LAYOUT_GLSL_GUARD
#endif

// One 8 x 8 tile of pixels per workgroup and one 4 x 2 packet of camera rays per invocation, as
// raycast.comp (shared/raycast_layout.h says why).
#define RENDER_TILE_X 8
#define RENDER_TILE_Y 8
#define RENDER_PACKET_X 4
#define RENDER_PACKET_Y 2
#define RENDER_INVOCATIONS (RENDER_TILE_X * RENDER_TILE_Y / (RENDER_PACKET_X * RENDER_PACKET_Y))

// The lights of a Run: a uniform texel buffer (RGBA32UI), RENDER_LIGHT_TEXELS texels per light,
// floats as their bits (engine/ops/render.cpp FlattenLights writes it, render.comp and RenderCpu
// read it through the same offsets):
//   +0 (kind RENDER_LIGHT_*, casts shadows 0/1, range, samples per side (area; else 1))
//   +1 (E rgb, spot angle scale): colour · intensity; area: radiance · area / samples²
//   +2 (position, or a directional light's unit travel direction; spot angle offset)
//   +3 (spot axis / area normal, unit; 0)
//   +4 (area half edge along its width; 0)
//   +5 (area half edge along its height; 0)
#define RENDER_LIGHT_TEXELS 6

struct RenderParams {
  CameraParams cam;
  // world_from_cam rows, padded with the camera centre (raycast_layout.h's RaycastParams).
  real r00, r01, r02, cx;
  real r10, r11, r12, cy;
  real r20, r21, r22, cz;
  real ambient_r, ambient_g, ambient_b, exposure;
  real bg_r, bg_g, bg_b;  // display colour of misses, 0..1
  uint32_t light_count;
  uint32_t tone;         // RENDER_TONE_*
  uint32_t shadows;      // 0 / 1
  uint32_t mipmaps;      // 0: level 0 only
  uint32_t has_normals;  // the mesh has vertex normals
  uint32_t depth_z;      // 0: range, 1: z
  uint32_t tile_row_stride;  // tile_order.h
  uint32_t pad1, pad2;
};

#endif
