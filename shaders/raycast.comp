#version 450
// Ray-mesh depth: for each pixel centre, unproject with the camera (a specialization constant, as
// in remap.comp), rotate into the world, and find the closest hit in the BVH
// (shaders/shared/bvh_layout.h) with the tests of shaders/shared/bvh_math.h. The traversal is the
// same loop as the CPU reference in engine/core/bvh.cpp (Intersect); the GPU tests check that
// both give the same hits.
// Outputs per pixel (R32_UINT storage texel buffers): depth bits (range or z; 0 where nothing is
// hit or the camera sees no ray), the hit triangle's mesh index (0xffffffff: no hit) and, when
// asked, barycentrics (2 words) and the geometric normal in the world frame, facing the camera
// (3 words).
#extension GL_GOOGLE_include_directive : require
#include "shared/shim.h"
#include "shared/camera_math.h"
#include "shared/bvh_layout.h"
#include "shared/bvh_math.h"
#include "shared/raycast_layout.h"

layout(local_size_x = RAYCAST_TILE_X, local_size_y = RAYCAST_TILE_Y) in;
layout(constant_id = 0) const int MODEL = 0;
layout(constant_id = 1) const int HAS_FOV = 0;
layout(constant_id = 2) const int KIND = RAYCAST_RANGE;
layout(constant_id = 3) const int NODE_CHUNKS = 1;
layout(constant_id = 4) const int TRI_CHUNKS = 1;
layout(constant_id = 5) const int WANT_BARY = 0;
layout(constant_id = 6) const int WANT_NORMAL = 0;

layout(std140, set = 0, binding = 0) uniform ParamsBuffer { RaycastParams job; };
layout(set = 0, binding = 1) uniform usamplerBuffer node0;
layout(set = 0, binding = 2) uniform usamplerBuffer node1;
layout(set = 0, binding = 3) uniform usamplerBuffer node2;
layout(set = 0, binding = 4) uniform usamplerBuffer node3;
layout(set = 0, binding = 5) uniform usamplerBuffer node4;
layout(set = 0, binding = 6) uniform usamplerBuffer node5;
layout(set = 0, binding = 7) uniform usamplerBuffer node6;
layout(set = 0, binding = 8) uniform usamplerBuffer node7;
layout(set = 0, binding = 9) uniform usamplerBuffer tri0;
layout(set = 0, binding = 10) uniform usamplerBuffer tri1;
layout(set = 0, binding = 11) uniform usamplerBuffer tri2;
layout(set = 0, binding = 12) uniform usamplerBuffer tri3;
layout(set = 0, binding = 13) uniform usamplerBuffer tri4;
layout(set = 0, binding = 14) uniform usamplerBuffer tri5;
layout(set = 0, binding = 15) uniform usamplerBuffer tri6;
layout(set = 0, binding = 16) uniform usamplerBuffer tri7;
layout(set = 0, binding = 17, r32ui) uniform writeonly uimageBuffer out_depth;
layout(set = 0, binding = 18, r32ui) uniform writeonly uimageBuffer out_id;
layout(set = 0, binding = 19, r32ui) uniform writeonly uimageBuffer out_bary;
layout(set = 0, binding = 20, r32ui) uniform writeonly uimageBuffer out_normal;

// Texel k of node n. With one chunk (every mesh below 128 MiB of nodes on lavapipe) the chunk
// selection folds away at pipeline creation.
uvec4 node_texel(uint n, uint k) {
  if (NODE_CHUNKS == 1) return texelFetch(node0, int(n * 4u + k));
  uint c = n >> job.node_shift;
  int i = int((n & ((1u << job.node_shift) - 1u)) * 4u + k);
  if (c == 0u) return texelFetch(node0, i);
  if (c == 1u) return texelFetch(node1, i);
  if (c == 2u) return texelFetch(node2, i);
  if (c == 3u) return texelFetch(node3, i);
  if (c == 4u) return texelFetch(node4, i);
  if (c == 5u) return texelFetch(node5, i);
  if (c == 6u) return texelFetch(node6, i);
  return texelFetch(node7, i);
}
uvec4 tri_texel(uint t, uint k) {
  if (TRI_CHUNKS == 1) return texelFetch(tri0, int(t * 3u + k));
  uint c = t >> job.tri_shift;
  int i = int((t & ((1u << job.tri_shift) - 1u)) * 3u + k);
  if (c == 0u) return texelFetch(tri0, i);
  if (c == 1u) return texelFetch(tri1, i);
  if (c == 2u) return texelFetch(tri2, i);
  if (c == 3u) return texelFetch(tri3, i);
  if (c == 4u) return texelFetch(tri4, i);
  if (c == 5u) return texelFetch(tri5, i);
  if (c == 6u) return texelFetch(tri6, i);
  return texelFetch(tri7, i);
}

bool cam_unproject_px(vec2 px, out vec3 ray) {
  CameraParams c = job.cam;
  if (HAS_FOV == 0) c.cos_half_fov = -2.0;  // no fov limit: lets the check fold away
  if (MODEL == CAM_EQUIRECT) return equirect_unproject(c, px, ray);
  if (MODEL == CAM_PINHOLE) return pinhole_unproject(c, px, ray);
  if (MODEL == CAM_DOUBLE_SPHERE) return ds_unproject(c, px, ray);
  if (MODEL == CAM_KANNALA_BRANDT) return kb_unproject(c, px, ray);
  if (MODEL == CAM_UNIFIED) return ucm_unproject(c, px, ray);
  if (MODEL == CAM_EXT_UNIFIED) return eucm_unproject(c, px, ray);
  if (MODEL == CAM_RADTAN) return rt_unproject(c, px, ray);
  return fov_unproject(c, px, ray);
}

// State of one ray's closest-hit search.
vec3 g_org;
vec3 g_inv;
WoopRay g_ray;
float g_best;
uint g_hit;  // leaf-order triangle index, or 0xffffffff
float g_u;
float g_v;

void test_leaf(uint first, uint count) {
  for (uint i = first; i < first + count; ++i) {
    uvec4 a = tri_texel(i, 0u);
    uvec4 b = tri_texel(i, 1u);
    uvec4 c = tri_texel(i, 2u);
    float t, u, v;
    if (woop_intersect(g_ray, g_org, uintBitsToFloat(a.xyz), uintBitsToFloat(b.xyz), uintBitsToFloat(c.xyz), job.t_min,
                       g_best, t, u, v)) {
      g_best = t;
      g_hit = i;
      g_u = u;
      g_v = v;
    }
  }
}

void trace(vec3 org, vec3 dir) {
  g_org = org;
  g_inv = safe_inverse(dir);
  g_ray = woop_setup(dir);
  g_best = job.t_max;
  g_hit = 0xffffffffu;
  g_u = 0.0;
  g_v = 0.0;
  uint stack[BVH_STACK_SIZE];
  int sp = 0;
  uint node = 0u;
  for (;;) {
    uvec4 a0 = node_texel(node, 0u);
    uvec4 b0 = node_texel(node, 1u);
    uvec4 a1 = node_texel(node, 2u);
    uvec4 b1 = node_texel(node, 3u);
    float t0, t1;
    bool h0 = box_hit(uintBitsToFloat(a0.xyz), uintBitsToFloat(b0.xyz), g_org, g_inv, g_best, t0);
    bool h1 = box_hit(uintBitsToFloat(a1.xyz), uintBitsToFloat(b1.xyz), g_org, g_inv, g_best, t1);
    if (h0 && b0.w > 0u) {
      test_leaf(a0.w, b0.w);
      h0 = false;
    }
    if (h1 && b1.w > 0u) {
      test_leaf(a1.w, b1.w);
      h1 = false;
    }
    if (h0 && h1) {
      bool first0 = t0 <= t1;
      stack[sp++] = first0 ? a1.w : a0.w;
      node = first0 ? a0.w : a1.w;
    } else if (h0) {
      node = a0.w;
    } else if (h1) {
      node = a1.w;
    } else {
      if (sp == 0) break;
      node = stack[--sp];
    }
  }
}

void main() {
  uint x = gl_GlobalInvocationID.x;
  uint y = gl_GlobalInvocationID.y;
  uint w = uint(job.cam.width);
  if (x >= w || y >= uint(job.cam.height)) return;
  uint pixel = y * w + x;
  vec3 ray;
  bool ok = cam_unproject_px(vec2(float(x) + 0.5, float(y) + 0.5), ray);
  vec3 dir = vec3(job.r00 * ray.x + job.r01 * ray.y + job.r02 * ray.z, job.r10 * ray.x + job.r11 * ray.y + job.r12 * ray.z,
                  job.r20 * ray.x + job.r21 * ray.y + job.r22 * ray.z);
  g_hit = 0xffffffffu;
  if (ok) trace(vec3(job.cx, job.cy, job.cz), dir);
  bool hit = g_hit != 0xffffffffu;
  float depth = hit ? (KIND == RAYCAST_Z ? g_best * ray.z : g_best) : 0.0;
  uvec4 t0 = hit ? tri_texel(g_hit, 0u) : uvec4(0u, 0u, 0u, 0xffffffffu);
  imageStore(out_depth, int(pixel), uvec4(floatBitsToUint(depth)));
  imageStore(out_id, int(pixel), uvec4(t0.w));
  if (WANT_BARY != 0) {
    imageStore(out_bary, int(2u * pixel), uvec4(floatBitsToUint(hit ? g_u : 0.0)));
    imageStore(out_bary, int(2u * pixel + 1u), uvec4(floatBitsToUint(hit ? g_v : 0.0)));
  }
  if (WANT_NORMAL != 0) {
    vec3 n = vec3(0.0);
    if (hit) {
      vec3 p0 = uintBitsToFloat(t0.xyz);
      vec3 p1 = uintBitsToFloat(tri_texel(g_hit, 1u).xyz);
      vec3 p2 = uintBitsToFloat(tri_texel(g_hit, 2u).xyz);
      n = normalize(cross(p1 - p0, p2 - p0));
      n = dot(n, dir) > 0.0 ? -n : n;
    }
    imageStore(out_normal, int(3u * pixel), uvec4(floatBitsToUint(n.x)));
    imageStore(out_normal, int(3u * pixel + 1u), uvec4(floatBitsToUint(n.y)));
    imageStore(out_normal, int(3u * pixel + 2u), uvec4(floatBitsToUint(n.z)));
  }
}
