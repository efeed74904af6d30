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
#include "shared/aa_filter.h"

layout(local_size_x = REMAP_WORKGROUP_SIZE) in;
layout(constant_id = 0) const int SRC_MODEL = 0;
layout(constant_id = 1) const int DST_MODEL = 1;
layout(constant_id = 2) const int INTERP = REMAP_BILINEAR;
layout(constant_id = 3) const int CHANNELS = 3;
layout(constant_id = 4) const int WRITE_MASK = 1;
// 0 when the camera has no fov limit, so the check (a length() per call) folds away.
layout(constant_id = 5) const int SRC_FOV = 1;
layout(constant_id = 6) const int DST_FOV = 1;
// Remap plans (engine/ops/remap.h): REMAP_PLAN_NONE computes each position from the cameras;
// REMAP_PLAN_BUILD writes the positions (two float words per pixel, REMAP_PLAN_INVALID where the
// input does not see the ray) instead of sampling; REMAP_PLAN_RUN reads them back. BUILD and NONE
// run the same map_position, so a plan's outputs equal the direct kernel's bit for bit.
layout(constant_id = 7) const int PLAN = REMAP_PLAN_NONE;
// 1 when the input's mip pyramid is split (RemapperOptions::max_pyramid_texels): level 0 in
// in_texels, levels 1.. in in_hi_texels, their offsets counted from level 1.
layout(constant_id = 8) const int MIP_SPLIT = 0;

// A uniform buffer, not a storage buffer: CPU drivers (lavapipe) load storage-buffer fields per
// invocation lane, which was this kernel's largest cost; uniform fields are loaded once.
// (All scalars in 16-byte groups: std140 and std430 agree.)
layout(std140, set = 0, binding = 0) uniform ParamsBuffer { RemapParams job; };
// The input image's words, as an R32_UINT texel buffer: texel fetches are gathered with vector
// instructions on CPU drivers, where storage-buffer loads go lane by lane, and
// texel buffers may be far larger than maxStorageBufferRange.
layout(set = 0, binding = 1) uniform usamplerBuffer in_texels;
// A plan's positions (PLAN == REMAP_PLAN_RUN), one R32G32_UINT texel per output pixel.
layout(set = 0, binding = 2) uniform usamplerBuffer plan_texels;
// Levels 1.. of a split mip pyramid (MIP_SPLIT); read only while g_hi is set (fetch_in, l > 0).
layout(set = 0, binding = 3) uniform usamplerBuffer in_hi_texels;
bool g_hi = false;
uint in_words(uint i) {
  if (MIP_SPLIT != 0 && g_hi) return texelFetch(in_hi_texels, int(i)).r;
  return texelFetch(in_texels, int(i)).r;
}
// The output image and mask words, as R32_UINT storage texel buffers (image stores, for the
// same reason); a plan's words when PLAN == REMAP_PLAN_BUILD.
layout(set = 0, binding = 4, r32ui) uniform writeonly uimageBuffer out_img;
layout(set = 0, binding = 5, r32ui) uniform writeonly uimageBuffer mask_img;
void out_word(uint i, uint v) { imageStore(out_img, int(i), uvec4(v)); }

#include "pixel_io.glsl"

// One input pixel of a w x h image (or mip level) starting at pixel `first`, with the input's
// border rule: an equirect wraps in longitude, and a row beyond a pole is the row on the other
// side shifted by half a turn; other cameras clamp.
// A cube input's taps stay in the face tile of the position being sampled (level-0 pixels), not
// in its neighbour in the layout, which is another part of the sphere: set per sample.
int g_tile_x0 = 0;
int g_tile_y0 = 0;
void set_tile(vec2 px) {
  if (SRC_MODEL == CAM_CUBE) {
    g_tile_x0 = cube_tile_x0(job.src, px);
    g_tile_y0 = cube_tile_y0(job.src, px);
  }
}

vec4 fetch_in(int x, int y, int w, int h, uint first, int l) {
  if (SRC_MODEL == CAM_CUBE) {
    int s = cube_face_size(job.src) >> l;
    int x0 = g_tile_x0 >> l;
    int y0 = g_tile_y0 >> l;
    x = clamp(x, x0, x0 + s - 1);
    y = clamp(y, y0, y0 + s - 1);
  } else if (SRC_MODEL == CAM_EQUIRECT) {
    // Selects, not branches or an integer modulo: on CPU drivers (lavapipe) per-lane branches and
    // modulos here made the whole kernel 5x slower. x is in [-3, w + 2] (Lanczos-3 taps).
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
  g_hi = l > 0;
  return load_pixel(first + uint(y) * uint(w) + uint(x));
}

vec4 fetch(int x, int y) { return fetch_in(x, y, job.src.width, job.src.height, 0u, 0); }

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

// Lanczos-3: 6 x 6 taps, weights normalized per axis (CPU reference: the same).
float lanczos3(float x) {
  float ax = max(abs(x), 1e-6);
  float px = 3.14159265358979 * ax;
  return ax < 3.0 ? 3.0 * sin(px) * sin(px / 3.0) / (px * px) : 0.0;
}

vec4 sample_lanczos3(vec2 px) {
  vec2 q = px - vec2(0.5);
  vec2 f = floor(q);
  vec2 t = q - f;
  int x0 = int(f.x);
  int y0 = int(f.y);
  float wx[6];
  float wy[6];
  float sx = 0.0;
  float sy = 0.0;
  for (int i = 0; i < 6; ++i) {
    wx[i] = lanczos3(t.x - float(i - 2));
    wy[i] = lanczos3(t.y - float(i - 2));
    sx += wx[i];
    sy += wy[i];
  }
  vec4 acc = vec4(0.0);
  for (int j = 0; j < 6; ++j) {
    vec4 row = vec4(0.0);
    for (int i = 0; i < 6; ++i) row += wx[i] * fetch(x0 + i - 2, y0 + j - 2);
    acc += wy[j] * row;
  }
  return acc / (sx * sy);
}

// "aa": bilinear on mip level l at a level-0 position (already folded into the image).
vec4 sample_level(vec2 p, int l) {
  int w = job.src.width >> l;
  int h = job.src.height >> l;
  uint first = job.level_offset4[l >> 2][l & 3];
  set_tile(p);
  vec2 q = p * (1.0 / float(1 << l)) - vec2(0.5);
  vec2 f = floor(q);
  vec2 t = q - f;
  int x0 = int(f.x);
  int y0 = int(f.y);
  vec4 a = mix(fetch_in(x0, y0, w, h, first, l), fetch_in(x0 + 1, y0, w, h, first, l), t.x);
  vec4 b = mix(fetch_in(x0, y0 + 1, w, h, first, l), fetch_in(x0 + 1, y0 + 1, w, h, first, l), t.x);
  return mix(a, b, t.y);
}

// "aa": the probe grid of shaders/shared/aa_filter.h over the footprint (a, b) at p.
vec4 sample_aa(vec2 p, vec2 a, vec2 b) {
  int na;
  int nb;
  vec2 sa;
  vec2 sb;
  float lod;
  aa_plan(a, b, job.src_levels, na, nb, sa, sb, lod);
  int l0 = int(floor(lod));
  int l1 = min(l0 + 1, job.src_levels - 1);
  float t = lod - float(l0);
  float w = float(job.src.width);
  float h = float(job.src.height);
  vec4 acc = vec4(0.0);
  for (int j = 0; j < nb; ++j) {
    for (int i = 0; i < na; ++i) {
      vec2 q = p + sa * (float(i) - 0.5 * float(na - 1)) + sb * (float(j) - 0.5 * float(nb - 1));
      q = aa_fold(q, w, h, SRC_MODEL == CAM_EQUIRECT);
      acc += mix(sample_level(q, l0), sample_level(q, l1), t);
    }
  }
  return acc / float(na * nb);
}

// On CPU drivers every instruction of a shader runs, masked, unless the compiler folds its
// branch away; so the interpolation is chosen by if/else on the specialization constant, each
// branch its own function, and nothing else.
vec4 sample_input(vec2 px) {
  set_tile(px);
  vec4 v;
  if (INTERP == REMAP_NEAREST) {
    v = fetch(int(floor(px.x)), int(floor(px.y)));
  } else if (INTERP == REMAP_BILINEAR) {
    v = sample_bilinear(px);
  } else if (INTERP == REMAP_LANCZOS3) {
    v = sample_lanczos3(px);
  } else {
    v = sample_bicubic(px);
  }
  return v;
}

// The input and output cameras: one plain `if` per model on the specialization constant
// (shared/camera_math.h's CAM_DEFINE_PROJECT, from the model registry), folded when the pipeline
// is created.
CAM_DEFINE_PROJECT(src_model_project, SRC_MODEL)
CAM_DEFINE_UNPROJECT(dst_model_unproject, DST_MODEL)

bool src_project(vec3 p, out vec2 px) {
  CameraParams c = job.src;
  if (SRC_FOV == 0) c.cos_half_fov = -2.0;  // no fov limit: lets the check fold away
  return src_model_project(c, p, px);
}

bool dst_unproject(vec2 px, out vec3 ray) {
  CameraParams c = job.dst;
  if (DST_FOV == 0) c.cos_half_fov = -2.0;
  return dst_model_unproject(c, px, ray);
}

// Output pixel (flat index) -> value and validity.
// Output pixel -> value and validity. Branch-free on purpose: on CPU drivers an early return
// under a per-pixel condition costs more than the work it skips (docs/performance.md).
// Output pixel position -> input pixel position and validity (of both cameras).
bool map_position(vec2 px_out, out vec2 px_in) {
  vec3 ray_out;
  bool ok_out = dst_unproject(px_out, ray_out);
  vec3 ray_in = vec3(job.r00 * ray_out.x + job.r01 * ray_out.y + job.r02 * ray_out.z,
                     job.r10 * ray_out.x + job.r11 * ray_out.y + job.r12 * ray_out.z,
                     job.r20 * ray_out.x + job.r21 * ray_out.y + job.r22 * ray_out.z);
  bool ok_in = src_project(ray_in, px_in);
  return ok_out && ok_in;
}

// "aa": d px_in / d px_out along one axis, by a forward difference REMAP_AA_STEP long; 0 where
// the neighbour is not seen; an equirect's across the seam the short way round.
vec2 derivative(vec2 p, bool ok, vec2 q) {
  const float h = float(REMAP_AA_STEP);
  vec2 d = (q - p) * (1.0 / h);
  if (SRC_MODEL == CAM_EQUIRECT) {
    float w = float(job.src.width);
    d.x -= w / h * round(d.x * h / w);
  }
  return ok ? d : vec2(0.0);
}

// Output pixel (x, y), flat index i -> input position and validity: from the cameras, or read
// from the plan.
bool input_position(uint x, uint y, uint i, out vec2 px_in) {
  if (PLAN == REMAP_PLAN_RUN) {
    uvec2 w = texelFetch(plan_texels, int(i)).xy;
    px_in = uintBitsToFloat(w);
    return w.x != REMAP_PLAN_INVALID;
  }
  vec2 px_out = vec2(float(x) + 0.5, float(y) + 0.5);
  bool ok_map = map_position(px_out, px_in);
  bool inside = SRC_MODEL == CAM_EQUIRECT || cam_in_image(job.src, px_in);
  return ok_map && inside;
}

bool remap_pixel(uint x, uint y, uint i, out vec4 value) {
  vec2 px_in;
  bool ok = input_position(x, y, i, px_in);
  vec2 p = ok ? px_in : vec2(0.5);  // an invalid position may be NaN or far away
  if (INTERP == REMAP_AA && PLAN == REMAP_PLAN_NONE) {
    vec2 px_out = vec2(float(x) + 0.5, float(y) + 0.5);
    vec2 pa;
    vec2 pb;
    bool ok_a = map_position(px_out + vec2(float(REMAP_AA_STEP), 0.0), pa);
    bool ok_b = map_position(px_out + vec2(0.0, float(REMAP_AA_STEP)), pb);
    vec2 a = derivative(p, ok && ok_a, pa);
    vec2 b = derivative(p, ok && ok_b, pb);
    value = sample_aa(p, a, b);
  } else {
    value = sample_input(p);
  }
  value = ok ? value : vec4(0.0);
  return ok;
}

// REMAP_PLAN_BUILD: the positions of the invocation's pixels, two words each (x, y bits).
void build_plan(uint first, uint x, uint y) {
  for (int k = 0; k < REMAP_PIXELS_PER_INVOCATION; ++k) {
    vec2 px_in;
    bool ok = input_position(x, y, first + uint(k), px_in);
    uint i = 2u * (first + uint(k));
    imageStore(out_img, int(i), uvec4(ok ? floatBitsToUint(px_in.x) : REMAP_PLAN_INVALID));
    imageStore(out_img, int(i + 1u), uvec4(ok ? floatBitsToUint(px_in.y) : REMAP_PLAN_INVALID));
    ++x;
    bool wrap = x == uint(job.dst.width);
    x = wrap ? 0u : x;
    y = wrap ? y + 1u : y;
  }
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
  if (PLAN == REMAP_PLAN_BUILD) {
    build_plan(first, x, y);
    return;
  }
  vec4 v[4];
  uint mask_word = 0u;
  for (int k = 0; k < REMAP_PIXELS_PER_INVOCATION; ++k) {
    // Past the last pixel (the last invocation's tail), values land in the buffer's padding.
    bool ok = remap_pixel(x, y, first + uint(k), v[k]);
    mask_word |= all(bvec2(ok, first + uint(k) < count)) ? 0xffu << (uint(k) * 8u) : 0u;
    ++x;
    bool wrap = x == w;
    x = wrap ? 0u : x;
    y = wrap ? y + 1u : y;
  }
  store4(first, v[0], v[1], v[2], v[3]);
  if (WRITE_MASK != 0) imageStore(mask_img, int(first / 4u), uvec4(mask_word));
}
