#version 450
// Shaded rendering (engine/ops/render.h): per pixel centre, the ray of the camera model (a
// specialization constant, camera_rays.glsl), its closest hit in the BVH (bvh_traverse.glsl; the
// camera rays as packets of 4 x 2 pixels per invocation, as raycast.comp traces them), shaded as
// the CPU reference RenderCpu (engine/ops/render.cpp) shades it, with the math of
// shared/render_math.h. Scene arrays (uniform texel buffers; engine/ops/render.cpp Flatten):
//   tris (RGBA32UI, 2 per mesh triangle): (i0, i1, i2, material), (geometric normal xyz, lod_base)
//   verts (RGBA32UI, 2 per vertex): (normal xyz, u), (v, RGBA8 linear colour, 0, 0)
//   materials (RGBA32UI, 2 each): (base colour rgba), (emissive rgb, texture or 0xffffffff)
//   tex_info (RGBA32UI): per texture (first level entry, levels, w0, h0), per level (offset, w, h, 0)
//   texels (RGBA8 UNORM): sRGB-encoded, every level of every texture
//   lights (RGBA32UI, RENDER_LIGHT_TEXELS each): shared/render_layout.h
// Outputs (R32UI storage texel buffers): RGBA8 per pixel (alpha = 255 on a hit, the mask), depth bits.
#extension GL_GOOGLE_include_directive : require
#include "shared/shim.h"
#include "shared/camera_math.h"
#include "shared/tile_order.h"
#include "shared/render_math.h"
#include "shared/render_layout.h"
#define BVH_SET 0
#define BVH_BINDING 7
#define BVH_PACKET (RENDER_PACKET_X * RENDER_PACKET_Y)
#include "bvh_traverse.glsl"
#include "camera_rays.glsl"

layout(local_size_x = RENDER_INVOCATIONS) in;

layout(std140, set = 0, binding = 0) uniform ParamsBuffer { RenderParams job; };
layout(set = 0, binding = 1) uniform usamplerBuffer tris;
layout(set = 0, binding = 2) uniform usamplerBuffer verts;
layout(set = 0, binding = 3) uniform usamplerBuffer materials;
layout(set = 0, binding = 4) uniform usamplerBuffer tex_info;
layout(set = 0, binding = 5) uniform samplerBuffer texels;
layout(set = 0, binding = 6) uniform usamplerBuffer lights;
// 7 .. 7 + BVH_BINDING_COUNT - 1: the BVH
layout(set = 0, binding = 7 + BVH_BINDING_COUNT, r32ui) uniform writeonly uimageBuffer out_rgba;
layout(set = 0, binding = 8 + BVH_BINDING_COUNT, r32ui) uniform writeonly uimageBuffer out_depth;

vec3 texel_linear(uint off, uint w, int x, int y) {
  vec4 c = texelFetch(texels, int(off + uint(y) * w + uint(x)));
  return vec3(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b));
}

// Bilinear, REPEAT, of one level entry; uv (0, 0) is the image's top-left corner (glTF).
vec3 bilinear(uvec4 level, vec2 uv) {
  uint off = level.x;
  int w = int(level.y);
  int h = int(level.z);
  float x = uv.x * float(w) - 0.5;
  float y = uv.y * float(h) - 0.5;
  float fx0 = floor(x);
  float fy0 = floor(y);
  float ax = x - fx0;
  float ay = y - fy0;
  int x0 = int(mod(fx0, float(w)));
  int y0 = int(mod(fy0, float(h)));
  x0 = min(x0, w - 1);
  y0 = min(y0, h - 1);
  int x1 = x0 + 1 == w ? 0 : x0 + 1;
  int y1 = y0 + 1 == h ? 0 : y0 + 1;
  vec3 top = texel_linear(off, uint(w), x0, y0) * (1.0 - ax) + texel_linear(off, uint(w), x1, y0) * ax;
  vec3 bot = texel_linear(off, uint(w), x0, y1) * (1.0 - ax) + texel_linear(off, uint(w), x1, y1) * ax;
  return top * (1.0 - ay) + bot * ay;
}

vec3 sample_texture(uint tex, vec2 uv, float lod) {
  uvec4 info = texelFetch(tex_info, int(tex));
  float max_level = float(info.y - 1u);
  lod = job.mipmaps != 0u ? clamp(lod, 0.0, max_level) : 0.0;
  if (!(lod >= 0.0)) lod = 0.0;  // NaN
  float l0 = floor(lod);
  float a = lod - l0;
  uint i0 = info.x + uint(l0);
  vec3 c0 = bilinear(texelFetch(tex_info, int(i0)), uv);
  if (a <= 0.0) return c0;
  return c0 * (1.0 - a) + bilinear(texelFetch(tex_info, int(i0 + 1u)), uv) * a;
}

vec3 vert_normal(uint v) { return uintBitsToFloat(texelFetch(verts, int(2u * v)).xyz); }

vec3 shade(vec3 org, vec3 dir, float spread, BvhHit hit) {
  uint tri = bvh_mesh_triangle(hit.tri);
  uvec4 t0 = texelFetch(tris, int(2u * tri));
  uvec4 t1 = texelFetch(tris, int(2u * tri + 1u));
  float bu = hit.u;
  float bv = hit.v;
  float bw = 1.0 - bu - bv;
  vec3 ng = uintBitsToFloat(t1.xyz);
  if (dot(ng, dir) > 0.0) ng = -ng;
  uvec4 va0 = texelFetch(verts, int(2u * t0.x));
  uvec4 va1 = texelFetch(verts, int(2u * t0.y));
  uvec4 va2 = texelFetch(verts, int(2u * t0.z));
  uvec4 vb0 = texelFetch(verts, int(2u * t0.x + 1u));
  uvec4 vb1 = texelFetch(verts, int(2u * t0.y + 1u));
  uvec4 vb2 = texelFetch(verts, int(2u * t0.z + 1u));
  vec3 ns = ng;
  if (job.has_normals != 0u) {
    vec3 s = bw * uintBitsToFloat(va0.xyz) + bu * uintBitsToFloat(va1.xyz) + bv * uintBitsToFloat(va2.xyz);
    float len = length(s);
    if (len > 1e-12) {
      ns = s / len;
      if (dot(ns, ng) < 0.0) ns = -ns;
    }
  }
  vec2 uv = vec2(bw * uintBitsToFloat(va0.w) + bu * uintBitsToFloat(va1.w) + bv * uintBitsToFloat(va2.w),
                 bw * uintBitsToFloat(vb0.x) + bu * uintBitsToFloat(vb1.x) + bv * uintBitsToFloat(vb2.x));
  vec4 vcol = bw * unpackUnorm4x8(vb0.y) + bu * unpackUnorm4x8(vb1.y) + bv * unpackUnorm4x8(vb2.y);
  uvec4 m0 = texelFetch(materials, int(2u * t0.w));
  uvec4 m1 = texelFetch(materials, int(2u * t0.w + 1u));
  vec3 albedo = uintBitsToFloat(m0.xyz) * vcol.xyz;
  if (m1.w != 0xffffffffu) {
    uvec4 info = texelFetch(tex_info, int(m1.w));
    float lod = cone_lod(uintBitsToFloat(t1.w), float(info.z), float(info.w), spread, hit.t, abs(dot(ng, dir)));
    albedo *= sample_texture(m1.w, uv, lod);
  }
  vec3 p = org + hit.t * dir;
  float eps = shadow_offset(p, hit.t);
  vec3 p_off = p + eps * ng;
  vec3 irr = vec3(job.ambient_r, job.ambient_g, job.ambient_b);
  for (uint i = 0u; i < job.light_count; ++i) {
    int base = int(uint(RENDER_LIGHT_TEXELS) * i);
    uvec4 l0 = texelFetch(lights, base);
    uvec4 l1 = texelFetch(lights, base + 1);
    uvec4 l2 = texelFetch(lights, base + 2);
    vec3 e = uintBitsToFloat(l1.xyz);
    vec3 q = uintBitsToFloat(l2.xyz);
    vec3 axis = uintBitsToFloat(texelFetch(lights, base + 3).xyz);
    uint kind = l0.x;
    int n = kind == uint(RENDER_LIGHT_AREA) ? int(l0.w) : 1;
    vec3 eu = vec3(0.0);
    vec3 ev = vec3(0.0);
    if (kind == uint(RENDER_LIGHT_AREA)) {
      eu = uintBitsToFloat(texelFetch(lights, base + 4).xyz);
      ev = uintBitsToFloat(texelFetch(lights, base + 5).xyz);
    }
    for (int k = 0; k < n * n; ++k) {
      vec3 l;
      vec3 target = q;
      float scale = 1.0;
      if (kind == uint(RENDER_LIGHT_DIRECTIONAL)) {
        l = -q;
      } else {
        if (kind == uint(RENDER_LIGHT_AREA)) target = area_sample_point(q, eu, ev, n, k);
        vec3 d = target - p;
        float dist = length(d);
        if (!(dist > 0.0)) continue;
        l = d / dist;
        if (kind == uint(RENDER_LIGHT_AREA)) {
          scale = area_sample_factor(axis, l, dist);
        } else {
          scale = point_falloff(dist, uintBitsToFloat(l0.z));
          if (kind == uint(RENDER_LIGHT_SPOT))
            scale *= spot_attenuation(-dot(axis, l), uintBitsToFloat(l1.w), uintBitsToFloat(l2.w));
        }
      }
      if (dot(ng, l) <= 0.0) continue;  // the light is behind the surface
      float c = dot(ns, l);
      if (c <= 0.0 || scale <= 0.0) continue;
      if (job.shadows != 0u && l0.y != 0u) {
        float t_max = kind == uint(RENDER_LIGHT_DIRECTIONAL) ? uintBitsToFloat(0x7f800000u) : length(target - p_off) * (1.0 - 1e-5);
        if (bvh_any_hit(p_off, l, 0.0, t_max)) continue;
      }
      irr += e * (c * scale);
    }
  }
  return uintBitsToFloat(m1.xyz) + albedo * irr;
}

uint pack_display(vec3 d, uint alpha) {
  uvec3 b = uvec3(floor(clamp(d, 0.0, 1.0) * 255.0 + 0.5));
  return b.x | (b.y << 8) | (b.z << 16) | (alpha << 24);
}

void main() {
  uint w = uint(job.cam.width);
  uint h = uint(job.cam.height);
  uint x0, y0;
  packet_first_pixel(gl_WorkGroupID.x, gl_WorkGroupID.y, gl_LocalInvocationID.x, job.tile_row_stride, gl_NumWorkGroups.y,
                     RENDER_TILE_X, RENDER_TILE_Y, RENDER_PACKET_X, RENDER_PACKET_Y, x0, y0);
  vec3 rays[BVH_PACKET];  // camera frame
  vec3 dirs[BVH_PACKET];  // world frame
  bool valid[BVH_PACKET];
  camera_packet_rays(job.cam, vec3(job.r00, job.r01, job.r02), vec3(job.r10, job.r11, job.r12),
                     vec3(job.r20, job.r21, job.r22), x0, y0, RENDER_PACKET_X, rays, dirs, valid);
  vec3 org = vec3(job.cx, job.cy, job.cz);
  BvhHit hits[BVH_PACKET];
  bvh_closest_hit_packet(org, dirs, valid, 0.0, uintBitsToFloat(0x7f800000u), hits);
  for (int r = 0; r < BVH_PACKET; ++r) {
    uint x = x0 + uint(r % RENDER_PACKET_X), y = y0 + uint(r / RENDER_PACKET_X);
    if (x >= w || y >= h) continue;
    uint pixel = y * w + x;
    vec2 px = vec2(float(x) + 0.5, float(y) + 0.5);
    vec3 ray = rays[r];
    BvhHit hit = hits[r];
    uint rgba = pack_display(vec3(job.bg_r, job.bg_g, job.bg_b), 0u);
    float depth = 0.0;
    if (hit.tri != BVH_NO_HIT) {
      // Spread angle: the chord to the neighbouring pixel centres' rays (camera frame), the larger.
      float spread = 0.0;
      vec3 nb;
      if (cam_unproject_px(job.cam, px + vec2(1.0, 0.0), nb) || cam_unproject_px(job.cam, px - vec2(1.0, 0.0), nb))
        spread = max(spread, length(nb - ray));
      if (cam_unproject_px(job.cam, px + vec2(0.0, 1.0), nb) || cam_unproject_px(job.cam, px - vec2(0.0, 1.0), nb))
        spread = max(spread, length(nb - ray));
      vec3 rad = shade(org, dirs[r], spread, hit);
      int tone = int(job.tone);
      vec3 d = vec3(linear_to_srgb(tone_map(tone, job.exposure * rad.x)), linear_to_srgb(tone_map(tone, job.exposure * rad.y)),
                    linear_to_srgb(tone_map(tone, job.exposure * rad.z)));
      rgba = pack_display(d, 255u);
      depth = job.depth_z != 0u ? hit.t * ray.z : hit.t;
    }
    imageStore(out_rgba, int(pixel), uvec4(rgba));
    imageStore(out_depth, int(pixel), uvec4(floatBitsToUint(depth)));
  }
}
