#version 450
// The virtual camera: for each output pixel, unproject with the output camera, rotate into the
// input camera's frame, project with the input camera, sample the input image.
// Pixel storage is selected at compile time (PIXEL_U8 / PIXEL_U16 / PIXEL_F32, tightly packed,
// interleaved); models, interpolation and channel count are specialization constants, so each
// pipeline is straight-line code for one model pair.
// Each invocation writes REMAP_PIXELS_PER_INVOCATION consecutive pixels of the flattened output,
// so it owns whole 32-bit words of the output and mask (no byte stores, no atomics).
#extension GL_GOOGLE_include_directive : require
#include "shared/shim.h"
#include "shared/camera_math.h"
#include "shared/remap_layout.h"

layout(local_size_x = REMAP_WORKGROUP_SIZE) in;
layout(constant_id = 0) const int SRC_MODEL = 0;
layout(constant_id = 1) const int DST_MODEL = 1;
layout(constant_id = 2) const int INTERP = REMAP_BILINEAR;
layout(constant_id = 3) const int CHANNELS = 3;
layout(constant_id = 4) const int WRITE_MASK = 1;
// 0 when the camera has no fov limit, so the check (a length() per call) folds away.
layout(constant_id = 5) const int SRC_FOV = 1;
layout(constant_id = 6) const int DST_FOV = 1;

// A uniform buffer, not a storage buffer: CPU drivers (lavapipe) load storage-buffer fields per
// invocation lane, which was this kernel's largest cost; uniform fields are loaded once.
// (All scalars in 16-byte groups: std140 and std430 agree.)
layout(std140, set = 0, binding = 0) uniform ParamsBuffer { RemapParams job; };
// The input image's words, as an R32_UINT texel buffer: texel fetches are gathered with vector
// instructions on CPU drivers, where storage-buffer loads go lane by lane, and
// texel buffers may be far larger than maxStorageBufferRange.
layout(set = 0, binding = 1) uniform usamplerBuffer in_texels;
uint in_words(uint i) { return texelFetch(in_texels, int(i)).r; }
// The output image and mask words, as R32_UINT storage texel buffers (image stores, for the
// same reason).
layout(set = 0, binding = 2, r32ui) uniform writeonly uimageBuffer out_img;
layout(set = 0, binding = 3, r32ui) uniform writeonly uimageBuffer mask_img;
void out_word(uint i, uint v) { imageStore(out_img, int(i), uvec4(v)); }

// One input pixel (channels in x, y, z, w) with as few 32-bit loads as its layout allows: the
// loads are gathers, the main cost of sampling. 8-bit RGB is uploaded as RGBx (one word per
// pixel, engine/ops/remap.cpp); 16-bit RGB has a spare word past the image, so the second word
// of the last pixel can be read.
#if defined(PIXEL_U8)
const float kMaxValue = 255.0;
vec4 load_pixel(uint i) {
  if (CHANNELS == 1) return vec4(float((in_words(i >> 2) >> ((i & 3u) * 8u)) & 0xffu), 0.0, 0.0, 0.0);
  if (CHANNELS == 4) return unpackUnorm4x8(in_words(i)) * 255.0;
  if (CHANNELS == 2) return vec4(unpackUnorm4x8(in_words(i >> 1) >> ((i & 1u) * 16u)).xy * 255.0, 0.0, 0.0);
  return vec4(unpackUnorm4x8(in_words(i)).xyz * 255.0, 0.0);  // RGB is stored as RGBx: one word
}
#elif defined(PIXEL_U16)
const float kMaxValue = 65535.0;
vec2 u16x2(uint w) { return vec2(float(w & 0xffffu), float(w >> 16)); }
vec4 load_pixel(uint i) {
  if (CHANNELS == 1) return vec4(float((in_words(i >> 1) >> ((i & 1u) * 16u)) & 0xffffu), 0.0, 0.0, 0.0);
  if (CHANNELS == 2) return vec4(u16x2(in_words(i)), 0.0, 0.0);
  if (CHANNELS == 4) return vec4(u16x2(in_words(2u * i)), u16x2(in_words(2u * i + 1u)));
  uint h = 3u * i;  // RGB: 3 half-words from half-word h
  uint w0 = in_words(h >> 1);
  uint w1 = in_words((h >> 1) + 1u);
  return (h & 1u) == 0u ? vec4(u16x2(w0), float(w1 & 0xffffu), 0.0) : vec4(float(w0 >> 16), u16x2(w1), 0.0);
}
#elif defined(PIXEL_F32)
vec4 load_pixel(uint i) {
  uint b = i * uint(CHANNELS);
  vec4 v = vec4(uintBitsToFloat(in_words(b)), 0.0, 0.0, 0.0);
  if (CHANNELS > 1) v.y = uintBitsToFloat(in_words(b + 1u));
  if (CHANNELS > 2) v.z = uintBitsToFloat(in_words(b + 2u));
  if (CHANNELS > 3) v.w = uintBitsToFloat(in_words(b + 3u));
  return v;
}
#else
#error "define PIXEL_U8, PIXEL_U16 or PIXEL_F32"
#endif

// One input pixel, with the input's border rule: an equirect wraps in longitude, and a row
// beyond a pole is the row on the other side shifted by half a turn; other cameras clamp.
vec4 fetch(int x, int y) {
  int w = job.src.width;
  int h = job.src.height;
  if (SRC_MODEL == CAM_EQUIRECT) {
    // Selects, not branches or an integer modulo: on CPU drivers (lavapipe) per-lane branches and
    // modulos here made the whole kernel 5x slower. x is in [-2, w + 1] (bicubic taps).
    bool flip = y < 0 || y >= h;
    y = y < 0 ? -1 - y : (y >= h ? 2 * h - 1 - y : y);
    x += flip ? w / 2 : 0;
    x = x < 0 ? x + w : x;
    x = x >= w ? x - w : x;
    x = x >= w ? x - w : x;
  } else {
    x = clamp(x, 0, w - 1);
    y = clamp(y, 0, h - 1);
  }
  return load_pixel(uint(y) * uint(w) + uint(x));
}

// Catmull-Rom weights (Keys' cubic with a = -0.5) for the four taps around t in [0, 1).
vec4 cubic_weights(float t) {
  float t2 = t * t;
  float t3 = t2 * t;
  return vec4(-0.5 * t3 + t2 - 0.5 * t, 1.5 * t3 - 2.5 * t2 + 1.0, -1.5 * t3 + 2.0 * t2 + 0.5 * t, 0.5 * t3 - 0.5 * t2);
}

vec4 sample_bilinear(vec2 px) {
  vec2 q = px - vec2(0.5);  // pixel centres at integer + 0.5
  vec2 f = floor(q);
  vec2 t = q - f;
  int x0 = int(f.x);
  int y0 = int(f.y);
  vec4 a = mix(fetch(x0, y0), fetch(x0 + 1, y0), t.x);
  vec4 b = mix(fetch(x0, y0 + 1), fetch(x0 + 1, y0 + 1), t.x);
  return mix(a, b, t.y);
}

vec4 sample_bicubic(vec2 px) {
  vec2 q = px - vec2(0.5);
  vec2 f = floor(q);
  vec2 t = q - f;
  int x0 = int(f.x);
  int y0 = int(f.y);
  vec4 wx = cubic_weights(t.x);
  vec4 wy = cubic_weights(t.y);
  vec4 acc = vec4(0.0);
  for (int j = 0; j < 4; ++j) {
    vec4 row = wx.x * fetch(x0 - 1, y0 - 1 + j) + wx.y * fetch(x0, y0 - 1 + j) + wx.z * fetch(x0 + 1, y0 - 1 + j) +
               wx.w * fetch(x0 + 2, y0 - 1 + j);
    acc += wy[j] * row;
  }
  return acc;
}

// On CPU drivers every instruction of a shader runs, masked, unless the compiler folds its
// branch away; so the interpolation is chosen by if/else on the specialization constant, each
// branch its own function, and nothing else.
vec4 sample_input(vec2 px) {
  vec4 v;
  if (INTERP == REMAP_NEAREST) {
    v = fetch(int(floor(px.x)), int(floor(px.y)));
  } else if (INTERP == REMAP_BILINEAR) {
    v = sample_bilinear(px);
  } else {
    v = sample_bicubic(px);
  }
  return v;
}

// The input and output cameras. The model tests are on specialization constants, so they fold
// when the pipeline is created. (Calling camera_math.h's cam_project(model, ...) with the
// constant as an argument did not fold on Mesa 22.3's lavapipe: every model's code ran, with
// masks, several times slower.)
bool src_project(vec3 p, out vec2 px) {
  CameraParams c = job.src;
  if (SRC_FOV == 0) c.cos_half_fov = -2.0;  // no fov limit: lets the check fold away
  if (SRC_MODEL == CAM_EQUIRECT) return equirect_project(c, p, px);
  if (SRC_MODEL == CAM_PINHOLE) return pinhole_project(c, p, px);
  if (SRC_MODEL == CAM_DOUBLE_SPHERE) return ds_project(c, p, px);
  if (SRC_MODEL == CAM_KANNALA_BRANDT) return kb_project(c, p, px);
  if (SRC_MODEL == CAM_UNIFIED) return ucm_project(c, p, px);
  if (SRC_MODEL == CAM_EXT_UNIFIED) return eucm_project(c, p, px);
  if (SRC_MODEL == CAM_RADTAN) return rt_project(c, p, px);
  return fov_project(c, p, px);
}

bool dst_unproject(vec2 px, out vec3 ray) {
  CameraParams c = job.dst;
  if (DST_FOV == 0) c.cos_half_fov = -2.0;
  if (DST_MODEL == CAM_EQUIRECT) return equirect_unproject(c, px, ray);
  if (DST_MODEL == CAM_PINHOLE) return pinhole_unproject(c, px, ray);
  if (DST_MODEL == CAM_DOUBLE_SPHERE) return ds_unproject(c, px, ray);
  if (DST_MODEL == CAM_KANNALA_BRANDT) return kb_unproject(c, px, ray);
  if (DST_MODEL == CAM_UNIFIED) return ucm_unproject(c, px, ray);
  if (DST_MODEL == CAM_EXT_UNIFIED) return eucm_unproject(c, px, ray);
  if (DST_MODEL == CAM_RADTAN) return rt_unproject(c, px, ray);
  return fov_unproject(c, px, ray);
}

// Output pixel (flat index) -> value and validity.
// Output pixel -> value and validity. Branch-free on purpose: on CPU drivers an early return
// under a per-pixel condition costs more than the work it skips (docs/performance.md).
bool remap_pixel(uint x, uint y, out vec4 value) {
  vec2 px_out = vec2(float(x) + 0.5, float(y) + 0.5);
  vec3 ray_out;
  bool ok_out = dst_unproject(px_out, ray_out);
  vec3 ray_in = vec3(job.r00 * ray_out.x + job.r01 * ray_out.y + job.r02 * ray_out.z,
                     job.r10 * ray_out.x + job.r11 * ray_out.y + job.r12 * ray_out.z,
                     job.r20 * ray_out.x + job.r21 * ray_out.y + job.r22 * ray_out.z);
  vec2 px_in;
  bool ok_in = src_project(ray_in, px_in);
  bool inside = SRC_MODEL == CAM_EQUIRECT || cam_in_image(job.src, px_in);
  bool ok = all(bvec3(ok_out, ok_in, inside));
  value = sample_input(ok ? px_in : vec2(0.5));  // an invalid position may be NaN or far away
  value = ok ? value : vec4(0.0);
  return ok;
}

#if defined(PIXEL_U8)
uint q(float v) { return uint(clamp(round(v), 0.0, kMaxValue)); }
uint pack4(float a, float b, float c, float d) { return q(a) | (q(b) << 8u) | (q(c) << 16u) | (q(d) << 24u); }
#elif defined(PIXEL_U16)
uint q(float v) { return uint(clamp(round(v), 0.0, kMaxValue)); }
uint pack2(float a, float b) { return q(a) | (q(b) << 16u); }
#endif

// Writes the CHANNELS values of 4 consecutive pixels, starting at the word of pixel `first`
// (first is a multiple of 4, so that word boundary is exact for every channel count and type).
void store4(uint first, vec4 v0, vec4 v1, vec4 v2, vec4 v3) {
#if defined(PIXEL_U8)
  uint b = first * uint(CHANNELS) / 4u;
  if (CHANNELS == 1) {
    out_word(b, pack4(v0.x, v1.x, v2.x, v3.x));
  } else if (CHANNELS == 2) {
    out_word(b, pack4(v0.x, v0.y, v1.x, v1.y));
    out_word(b + 1u, pack4(v2.x, v2.y, v3.x, v3.y));
  } else if (CHANNELS == 3) {
    out_word(b, pack4(v0.x, v0.y, v0.z, v1.x));
    out_word(b + 1u, pack4(v1.y, v1.z, v2.x, v2.y));
    out_word(b + 2u, pack4(v2.z, v3.x, v3.y, v3.z));
  } else {
    out_word(b, pack4(v0.x, v0.y, v0.z, v0.w));
    out_word(b + 1u, pack4(v1.x, v1.y, v1.z, v1.w));
    out_word(b + 2u, pack4(v2.x, v2.y, v2.z, v2.w));
    out_word(b + 3u, pack4(v3.x, v3.y, v3.z, v3.w));
  }
#elif defined(PIXEL_U16)
  uint b = first * uint(CHANNELS) / 2u;
  if (CHANNELS == 1) {
    out_word(b, pack2(v0.x, v1.x));
    out_word(b + 1u, pack2(v2.x, v3.x));
  } else if (CHANNELS == 2) {
    out_word(b, pack2(v0.x, v0.y));
    out_word(b + 1u, pack2(v1.x, v1.y));
    out_word(b + 2u, pack2(v2.x, v2.y));
    out_word(b + 3u, pack2(v3.x, v3.y));
  } else if (CHANNELS == 3) {
    out_word(b, pack2(v0.x, v0.y));
    out_word(b + 1u, pack2(v0.z, v1.x));
    out_word(b + 2u, pack2(v1.y, v1.z));
    out_word(b + 3u, pack2(v2.x, v2.y));
    out_word(b + 4u, pack2(v2.z, v3.x));
    out_word(b + 5u, pack2(v3.y, v3.z));
  } else {
    out_word(b, pack2(v0.x, v0.y));
    out_word(b + 1u, pack2(v0.z, v0.w));
    out_word(b + 2u, pack2(v1.x, v1.y));
    out_word(b + 3u, pack2(v1.z, v1.w));
    out_word(b + 4u, pack2(v2.x, v2.y));
    out_word(b + 5u, pack2(v2.z, v2.w));
    out_word(b + 6u, pack2(v3.x, v3.y));
    out_word(b + 7u, pack2(v3.z, v3.w));
  }
#else
  uint b = first * uint(CHANNELS);
  uint c = uint(CHANNELS);
  for (uint k = 0u; k < c; ++k) {
    out_word(b + k, floatBitsToUint(v0[k]));
    out_word(b + c + k, floatBitsToUint(v1[k]));
    out_word(b + 2u * c + k, floatBitsToUint(v2[k]));
    out_word(b + 3u * c + k, floatBitsToUint(v3[k]));
  }
#endif
}

void main() {
  // Groups are laid out 2D only because one dimension is limited to 65535 groups.
  uint invocation = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * uint(REMAP_WORKGROUP_SIZE) +
                    gl_LocalInvocationID.x;
  uint first = invocation * uint(REMAP_PIXELS_PER_INVOCATION);
  uint w = uint(job.dst.width);
  uint count = w * uint(job.dst.height);
  if (first >= count) return;
  // Row and column of the first pixel without an integer division (scalarized on CPU drivers):
  // a float estimate, corrected by one.
  uint y = uint(float(first) / float(w));
  if (y * w > first) --y;
  else if ((y + 1u) * w <= first) ++y;
  uint x = first - y * w;
  vec4 v[4];
  uint mask_word = 0u;
  for (int k = 0; k < REMAP_PIXELS_PER_INVOCATION; ++k) {
    // Past the last pixel (the last invocation's tail), values land in the buffer's padding.
    bool ok = remap_pixel(x, y, v[k]);
    mask_word |= all(bvec2(ok, first + uint(k) < count)) ? 0xffu << (uint(k) * 8u) : 0u;
    ++x;
    bool wrap = x == w;
    x = wrap ? 0u : x;
    y = wrap ? y + 1u : y;
  }
  store4(first, v[0], v[1], v[2], v[3]);
  if (WRITE_MASK != 0) imageStore(mask_img, int(first / 4u), uvec4(mask_word));
}
