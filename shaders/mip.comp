#version 450
// One level of an input's mip pyramid for the antialiased remap (engine/ops/remap.cpp): level
// l + 1 = the 2x2 box average of level l, in the input's device layout (8-bit RGB as RGBx), both
// levels in the same buffer. Integer formats round to nearest (floor(x + 0.5), exactly as
// engine/ops/remap_cpu.cpp's MipLevels); floats sum in the same order as it does.
// Each invocation writes 4 consecutive pixels of the new level (level offsets are multiples of
// 4 pixels), so it owns whole words.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64) in;
layout(constant_id = 0) const int CHANNELS = 3;

layout(push_constant) uniform Push {
  uint src_first;  // pixel offsets of the two levels in the buffer
  uint dst_first;
  int src_width;   // even; the new level is half of it in each direction
  int src_height;
} push;

layout(set = 0, binding = 0) uniform usamplerBuffer in_texels;
layout(set = 0, binding = 1, r32ui) uniform writeonly uimageBuffer out_img;
uint in_words(uint i) { return texelFetch(in_texels, int(i)).r; }
void out_word(uint i, uint v) { imageStore(out_img, int(i), uvec4(v)); }

#define PIXEL_IO_RGBX
#include "pixel_io.glsl"

vec4 box2x2(uint x, uint y) {
  uint w = uint(push.src_width);
  uint i = push.src_first + 2u * y * w + 2u * x;
  vec4 s = (load_pixel(i) + load_pixel(i + 1u)) + (load_pixel(i + w) + load_pixel(i + w + 1u));
#if defined(PIXEL_F32)
  return s * 0.25;
#else
  return floor(floor(s + 0.5) * 0.25 + 0.5);  // the sum rounded first: unpackUnorm4x8 * 255 is inexact
#endif
}

void main() {
  uint w = uint(push.src_width / 2);
  uint count = w * uint(push.src_height / 2);
  uint first = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * 256u + gl_LocalInvocationID.x * 4u;
  if (first >= count) return;
  vec4 v[4];
  for (uint k = 0u; k < 4u; ++k) {
    uint i = min(first + k, count - 1u);  // past the level's end: a copy, into the padding
    uint y = i / w;
    v[k] = box2x2(i - y * w, y);
  }
  store4(push.dst_first + first, v[0], v[1], v[2], v[3]);
}
