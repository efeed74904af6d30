// BVH traversal for any compute shader: closest hit, any hit (shadow rays) and the triangle data,
// over the arrays of engine/core/bvh.h (layout: shaders/shared/bvh_layout.h). The CPU reference
// is engine/core/bvh.cpp (Intersect, AnyHit): the same tests (shaders/shared/bvh_math.h) and the
// same node order for one ray (bvh_trace_ in bvh_trace_n.glsl says where the loops differ), and
// the GPU tests check that both find the same hits.
//
// Use:
//   #extension GL_GOOGLE_include_directive : require
//   #define BVH_SET 0
//   #define BVH_BINDING 4          // this shader's first BVH binding
//   #include "bvh_traverse.glsl"
// It declares BVH_BINDING_COUNT uniform texel buffers (usamplerBuffer) at bindings
// BVH_BINDING .. BVH_BINDING + BVH_BINDING_COUNT - 1 of set BVH_SET, and the specialization
// constants BVH_SPEC_NODE_CHUNKS .. BVH_SPEC_TRI_SHIFT (ids 100..103, bvh_layout.h; keep the
// shader's own ids below 100). On the C++ side, vircam::BvhScene (engine/ops/raycast.h) uploads a
// Bvh, binds it (Bind(set, BVH_BINDING)) and gives the specialization entries
// (specialization()); with gpu::ComputePipelineDesc the BVH's bindings are texel buffers, so they
// come after the shader's storage and uniform buffers.
//
// A shader may define BVH_PACKET (rays per packet, default 1) before the include, for
// bvh_closest_hit_packet: that many rays from one origin (a camera's pixels) walk the tree once
// for all of them, which on lavapipe is several times cheaper per ray than one ray per invocation
// (bvh_trace_n.glsl, included here once per packet size). The single-ray queries are always there.
//
// API (stable; the traversal behind it may change):
//   struct BvhHit { float t; uint tri; float u; float v; };  tri: leaf-order index, BVH_NO_HIT = miss
//   bool bvh_closest_hit(vec3 org, vec3 dir, float t_min, float t_max, out BvhHit hit)
//   bool bvh_any_hit(vec3 org, vec3 dir, float t_min, float t_max)   stops at the first hit
//   void bvh_closest_hit_packet(vec3 org, vec3 dir[BVH_PACKET], bool valid[BVH_PACKET], float t_min,
//                               float t_max, out BvhHit hit[BVH_PACKET])   ray r from org along dir[r];
//                               rays with valid[r] false get no hit
//   uint bvh_mesh_triangle(uint tri)          leaf-order index -> the mesh's triangle index
//   void bvh_triangle_vertices(uint tri, out vec3 p0, out vec3 p1, out vec3 p2)
// Hits have t in (t_min, t_max), t in units of |dir| (unit dir: the range); u, v are the
// barycentrics of p1 and p2. Triangles are double-sided; the test is watertight.
// Names beginning with bvh_ / BVH_ belong to this file.
#ifndef VIRCAM_BVH_TRAVERSE_GLSL
#define VIRCAM_BVH_TRAVERSE_GLSL

#if !defined(BVH_SET) || !defined(BVH_BINDING)
#error "define BVH_SET and BVH_BINDING before including bvh_traverse.glsl"
#endif

#include "shared/shim.h"
#include "shared/bvh_layout.h"
#include "shared/bvh_math.h"

#ifndef BVH_PACKET
#define BVH_PACKET 1
#endif

#define BVH_NO_HIT 0xffffffffu

layout(constant_id = BVH_SPEC_NODE_CHUNKS) const int BVH_NODE_CHUNKS = 1;
layout(constant_id = BVH_SPEC_TRI_CHUNKS) const int BVH_TRI_CHUNKS = 1;
layout(constant_id = BVH_SPEC_NODE_SHIFT) const uint BVH_NODE_SHIFT = 31u;
layout(constant_id = BVH_SPEC_TRI_SHIFT) const uint BVH_TRI_SHIFT = 31u;

layout(set = BVH_SET, binding = BVH_BINDING + 0) uniform usamplerBuffer bvh_node0;
layout(set = BVH_SET, binding = BVH_BINDING + 1) uniform usamplerBuffer bvh_node1;
layout(set = BVH_SET, binding = BVH_BINDING + 2) uniform usamplerBuffer bvh_node2;
layout(set = BVH_SET, binding = BVH_BINDING + 3) uniform usamplerBuffer bvh_node3;
layout(set = BVH_SET, binding = BVH_BINDING + 4) uniform usamplerBuffer bvh_node4;
layout(set = BVH_SET, binding = BVH_BINDING + 5) uniform usamplerBuffer bvh_node5;
layout(set = BVH_SET, binding = BVH_BINDING + 6) uniform usamplerBuffer bvh_node6;
layout(set = BVH_SET, binding = BVH_BINDING + 7) uniform usamplerBuffer bvh_node7;
layout(set = BVH_SET, binding = BVH_BINDING + 8) uniform usamplerBuffer bvh_tri0;
layout(set = BVH_SET, binding = BVH_BINDING + 9) uniform usamplerBuffer bvh_tri1;
layout(set = BVH_SET, binding = BVH_BINDING + 10) uniform usamplerBuffer bvh_tri2;
layout(set = BVH_SET, binding = BVH_BINDING + 11) uniform usamplerBuffer bvh_tri3;
layout(set = BVH_SET, binding = BVH_BINDING + 12) uniform usamplerBuffer bvh_tri4;
layout(set = BVH_SET, binding = BVH_BINDING + 13) uniform usamplerBuffer bvh_tri5;
layout(set = BVH_SET, binding = BVH_BINDING + 14) uniform usamplerBuffer bvh_tri6;
layout(set = BVH_SET, binding = BVH_BINDING + 15) uniform usamplerBuffer bvh_tri7;

struct BvhHit {
  float t;
  uint tri;  // leaf-order triangle index, BVH_NO_HIT on a miss
  float u;
  float v;
};

// Texel k of node n. With one chunk (every mesh below 128 MiB of nodes on lavapipe) the chunk
// selection folds away at pipeline creation.
uvec4 bvh_node_texel(uint n, uint k) {
  if (BVH_NODE_CHUNKS == 1) return texelFetch(bvh_node0, int(n * uint(BVH_NODE_TEXELS) + k));
  uint c = n >> BVH_NODE_SHIFT;
  int i = int((n & ((1u << BVH_NODE_SHIFT) - 1u)) * uint(BVH_NODE_TEXELS) + k);
  if (c == 0u) return texelFetch(bvh_node0, i);
  if (c == 1u) return texelFetch(bvh_node1, i);
  if (c == 2u) return texelFetch(bvh_node2, i);
  if (c == 3u) return texelFetch(bvh_node3, i);
  if (c == 4u) return texelFetch(bvh_node4, i);
  if (c == 5u) return texelFetch(bvh_node5, i);
  if (c == 6u) return texelFetch(bvh_node6, i);
  return texelFetch(bvh_node7, i);
}
uvec4 bvh_tri_texel(uint t, uint k) {
  if (BVH_TRI_CHUNKS == 1) return texelFetch(bvh_tri0, int(t * uint(BVH_TRIANGLE_TEXELS) + k));
  uint c = t >> BVH_TRI_SHIFT;
  int i = int((t & ((1u << BVH_TRI_SHIFT) - 1u)) * uint(BVH_TRIANGLE_TEXELS) + k);
  if (c == 0u) return texelFetch(bvh_tri0, i);
  if (c == 1u) return texelFetch(bvh_tri1, i);
  if (c == 2u) return texelFetch(bvh_tri2, i);
  if (c == 3u) return texelFetch(bvh_tri3, i);
  if (c == 4u) return texelFetch(bvh_tri4, i);
  if (c == 5u) return texelFetch(bvh_tri5, i);
  if (c == 6u) return texelFetch(bvh_tri6, i);
  return texelFetch(bvh_tri7, i);
}

uint bvh_mesh_triangle(uint tri) { return bvh_tri_texel(tri, 0u).w; }

void bvh_triangle_vertices(uint tri, out vec3 p0, out vec3 p1, out vec3 p2) {
  p0 = uintBitsToFloat(bvh_tri_texel(tri, 0u).xyz);
  p1 = uintBitsToFloat(bvh_tri_texel(tri, 1u).xyz);
  p2 = uintBitsToFloat(bvh_tri_texel(tri, 2u).xyz);
}

// Sorts (key, value) pairs ascending by key.
void bvh_order_(inout float ka, inout uint va, inout float kb, inout uint vb) {
  bool swap = kb < ka;
  float k = ka;
  uint v = va;
  ka = swap ? kb : ka;
  va = swap ? vb : va;
  kb = swap ? k : kb;
  vb = swap ? v : vb;
}

uint bvh_byte_(uint word, uint c) { return (word >> (8u * c)) & 0xffu; }

// Stack entries (shaders/shared/bvh_layout.h): first << 8 | count << 6 | offsets, 2 bits each.
uint bvh_entry_(uint first, uint count, uint o1, uint o2, uint o3) {
  return (first << 8) | (count << 6) | (o1 & 3u) | ((o2 & 3u) << 2) | ((o3 & 3u) << 4);
}
uint bvh_entry_count_(uint e) { return (e >> 6) & 3u; }
uint bvh_entry_next_(uint e) { return (e >> 8) + (e & 3u); }  // the node to visit next
uint bvh_entry_pop_(uint e) { return (e & 0xffffff00u) | ((bvh_entry_count_(e) - 1u) << 6) | ((e & 0x3fu) >> 2); }

#define BVH_N_ 1
#include "bvh_trace_n.glsl"
#undef BVH_N_
#if BVH_PACKET > 1
#define BVH_N_ BVH_PACKET
#include "bvh_trace_n.glsl"
#undef BVH_N_
#endif

bool bvh_closest_hit(vec3 org, vec3 dir, float t_min, float t_max, out BvhHit hit) {
  BvhHit h[1];
  bvh_trace_(org, vec3[1](dir), bool[1](true), t_min, t_max, false, h);
  hit = h[0];
  return hit.tri != BVH_NO_HIT;
}

bool bvh_any_hit(vec3 org, vec3 dir, float t_min, float t_max) {
  BvhHit h[1];
  bvh_trace_(org, vec3[1](dir), bool[1](true), t_min, t_max, true, h);
  return h[0].tri != BVH_NO_HIT;
}

void bvh_closest_hit_packet(vec3 org, vec3 dir[BVH_PACKET], bool valid[BVH_PACKET], float t_min, float t_max,
                            out BvhHit hit[BVH_PACKET]) {
  bvh_trace_(org, dir, valid, t_min, t_max, false, hit);
}

#endif
