// BVH traversal for any compute shader: closest hit, any hit (shadow rays) and the triangle data,
// over the arrays of engine/core/bvh.h (layout: shaders/shared/bvh_layout.h). The CPU reference
// is engine/core/bvh.cpp (Intersect, AnyHit): the same tests (shaders/shared/bvh_math.h) and the
// same node order (bvh_trace_ says where the loops differ), and the GPU tests check both agree.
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
// API (stable; the traversal behind it may change):
//   struct BvhHit { float t; uint tri; float u; float v; };  tri: leaf-order index, BVH_NO_HIT = miss
//   bool bvh_closest_hit(vec3 org, vec3 dir, float t_min, float t_max, out BvhHit hit)
//   bool bvh_any_hit(vec3 org, vec3 dir, float t_min, float t_max)   stops at the first hit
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

// One function for both queries; `any` is a constant at each call, so the driver's inliner folds it.
// The loop is shaped for SIMD drivers (lavapipe runs 8 invocations in step, and an `if` there is a
// change of the execution mask, not a branch: only a loop's exit skips code), measured in
// docs/performance.md, "Fourth round":
// - node steps run in an inner loop until the lane meets leaves (or has nothing left to visit);
//   the leaf loop below it then runs once for all lanes that stopped, instead of once per node
//   step; the leaves' triangles are tested later than the CPU reference tests them, which finds
//   the same closest hit (a tie between two triangles at exactly the same t may pick the other);
// - the inner children left to visit after the nearest go into one stack entry, as node + 2-bit
//   offsets (a node's inner children are consecutive nodes, shaders/shared/bvh_layout.h); the
//   entry being consumed stays in a register, so a step writes memory at most once.
// Nodes are visited in the CPU reference's order (engine/core/bvh.cpp Traverse: nearest inner
// child first, the same sorting network); as the closest t shrinks later, a lane may visit nodes
// the CPU culls, never fewer.
bool bvh_trace_(vec3 org, vec3 dir, float t_min, float t_max, bool any, out BvhHit hit) {
  vec3 inv = safe_inverse(dir);
  WoopRay ray = woop_setup(dir);
  hit.t = t_max;
  hit.tri = BVH_NO_HIT;
  hit.u = 0.0;
  hit.v = 0.0;
  const float inf = uintBitsToFloat(0x7f800000u);
  uint stack[BVH_MAX_DEPTH + 1];  // entries (bvh_layout.h, "Stack entries") below `top`
  int sp = 0;
  uint top = 0u;                  // the entry being consumed; count 0: none
  uint node = 0u;
  bool alive = true;              // `node` is still to visit
  uint leaves = 0u;               // bit c: child c of the node last visited is a leaf the ray enters
  uvec4 leaf_first = uvec4(0u);   // that node's children and kinds
  uint leaf_kinds = 0u;
  for (;;) {
    while (alive && leaves == 0u) {
      uvec4 w0 = bvh_node_texel(node, 0u);
      uvec4 child = bvh_node_texel(node, 1u);
      uvec4 qx = bvh_node_texel(node, 2u);  // qlo.x, qhi.x, qlo.y, qhi.y
      uvec4 qz = bvh_node_texel(node, 3u);  // qlo.z, qhi.z, kinds, 0
      vec3 origin = uintBitsToFloat(w0.xyz);
      vec3 step = vec3(uintBitsToFloat(bvh_byte_(w0.w, 0u) << 23), uintBitsToFloat(bvh_byte_(w0.w, 1u) << 23),
                       uintBitsToFloat(bvh_byte_(w0.w, 2u) << 23));
      float key[4];
      uint kids = 0u;  // inner children the ray enters
      for (uint c = 0u; c < 4u; ++c) {
        vec3 lo = vec3(bvh_plane(origin.x, step.x, bvh_byte_(qx.x, c)), bvh_plane(origin.y, step.y, bvh_byte_(qx.z, c)),
                       bvh_plane(origin.z, step.z, bvh_byte_(qz.x, c)));
        vec3 hi = vec3(bvh_plane(origin.x, step.x, bvh_byte_(qx.y, c)), bvh_plane(origin.y, step.y, bvh_byte_(qx.w, c)),
                       bvh_plane(origin.z, step.z, bvh_byte_(qz.y, c)));
        uint kind = bvh_byte_(qz.z, c);
        float tn;
        bool h = box_hit(lo, hi, org, inv, hit.t, tn) && kind != BVH_EMPTY_CHILD;
        leaves |= (h && kind != 0u) ? (1u << c) : 0u;
        bool inner = h && kind == 0u;
        key[c] = inner ? tn : inf;
        kids += inner ? 1u : 0u;
      }
      leaf_first = child;
      leaf_kinds = qz.z;
      uint v0 = child.x, v1 = child.y, v2 = child.z, v3 = child.w;
      uint first = min(min(key[0] < inf ? v0 : ~0u, key[1] < inf ? v1 : ~0u),
                       min(key[2] < inf ? v2 : ~0u, key[3] < inf ? v3 : ~0u));  // the first inner child entered
      float k0 = key[0], k1 = key[1], k2 = key[2], k3 = key[3];
      bvh_order_(k0, v0, k1, v1);
      bvh_order_(k2, v2, k3, v3);
      bvh_order_(k0, v0, k2, v2);
      bvh_order_(k1, v1, k3, v3);
      bvh_order_(k1, v1, k2, v2);
      if (kids > 1u) {
        if (bvh_entry_count_(top) != 0u) stack[sp++] = top;
        top = bvh_entry_(first, kids - 1u, v1 - first, v2 - first, v3 - first);
      }
      if (kids > 0u) {
        node = v0;
      } else {
        if (bvh_entry_count_(top) == 0u && sp > 0) top = stack[--sp];
        if (bvh_entry_count_(top) == 0u) {
          alive = false;
        } else {
          node = bvh_entry_next_(top);
          top = bvh_entry_pop_(top);
        }
      }
    }
    if (leaves == 0u) break;  // nothing to test and nothing left to visit
    // The triangles of the leaves met, one loop over all of them.
    uint cur = 0u;
    uint end = 0u;
    for (;;) {
      if (cur == end) {
        if (leaves == 0u) break;
        uint c = uint(findLSB(leaves));
        leaves &= leaves - 1u;
        cur = leaf_first[c];
        end = cur + bvh_byte_(leaf_kinds, c);
      }
      vec3 p0, p1, p2;
      bvh_triangle_vertices(cur, p0, p1, p2);
      float t, u, v;
      if (woop_intersect(ray, org, p0, p1, p2, t_min, hit.t, t, u, v)) {
        hit.t = t;
        hit.tri = cur;
        hit.u = u;
        hit.v = v;
        if (any) return true;
      }
      ++cur;
    }
    if (!alive) break;
  }
  return hit.tri != BVH_NO_HIT;
}

bool bvh_closest_hit(vec3 org, vec3 dir, float t_min, float t_max, out BvhHit hit) {
  return bvh_trace_(org, dir, t_min, t_max, false, hit);
}

bool bvh_any_hit(vec3 org, vec3 dir, float t_min, float t_max) {
  BvhHit hit;
  return bvh_trace_(org, dir, t_min, t_max, true, hit);
}

#endif
