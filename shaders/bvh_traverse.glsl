// BVH traversal for any compute shader: closest hit, any hit (shadow rays) and the triangle data,
// over the arrays of engine/core/bvh.h (layout: shaders/shared/bvh_layout.h). The CPU reference
// is engine/core/bvh.cpp (Intersect, AnyHit): the same tests (shaders/shared/bvh_math.h) and the
// same node order for one ray (bvh_trace_ says where the loops differ), and the GPU tests check
// that both find the same hits.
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
// A shader may define BVH_PACKET (rays per query, default 1) before the include: the queries then
// take that many rays from one origin (a camera's pixels) and walk the tree once for all of them,
// which on lavapipe is several times cheaper per ray than one ray per invocation (bvh_trace_).
//
// API (stable; the traversal behind it may change):
//   struct BvhHit { float t; uint tri; float u; float v; };  tri: leaf-order index, BVH_NO_HIT = miss
//   bool bvh_closest_hit(vec3 org, vec3 dir, float t_min, float t_max, out BvhHit hit)   [BVH_PACKET 1]
//   bool bvh_any_hit(vec3 org, vec3 dir, float t_min, float t_max)   stops at the first hit [BVH_PACKET 1]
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

// The traversal behind every query: BVH_PACKET rays from one origin walk the tree together, one
// packet per invocation. A node is visited if any of the packet's rays enters it (each with its
// own closest t so far), inner children in the order of the nearest entry among those rays, and
// every ray tests the triangles of every leaf visited; so each ray finds the closest hit it would
// find alone (the tests are the CPU reference's, engine/core/bvh.cpp), and the node fetches, the
// stack and the loop's bookkeeping are paid once per packet instead of once per ray. Rays with
// valid[r] false take part without hitting anything. `any` is a constant at each call, so the
// driver's inliner folds it; any hit ends the query once every valid ray has a hit.
// The loop is shaped for SIMD drivers (lavapipe runs 8 invocations in step, and an `if` there is a
// change of the execution mask, not a branch: only a loop's exit skips code), measured in
// docs/performance.md, "Fourth round" and "Fifth round":
// - node steps run in an inner loop until the packet meets leaves (or has nothing left to visit,
//   or must move a stack entry to or from memory); the leaf loop below it then runs once for all
//   invocations that stopped, instead of once per node step; the leaves' triangles are tested
//   later than the CPU reference tests them, which finds the same closest hit (a tie between two
//   triangles at exactly the same t may pick the other);
// - the inner children left to visit after the nearest go into one stack entry, as node + 2-bit
//   offsets (a node's inner children are consecutive nodes, shaders/shared/bvh_layout.h);
// - the entry being consumed and the four below it are registers (shifted as selects); older
//   entries go to a memory stack outside the node loop, so a node step does no per-lane memory
//   access for the stack.
// With one ray, nodes are visited in the CPU reference's order (engine/core/bvh.cpp Traverse:
// nearest inner child first, the same sorting network); as the closest t shrinks later, a ray may
// visit nodes the CPU culls, never fewer.
void bvh_trace_(vec3 org, vec3 dir[BVH_PACKET], bool valid[BVH_PACKET], float t_min, float t_max, bool any,
                out BvhHit hit[BVH_PACKET]) {
  const float inf = uintBitsToFloat(0x7f800000u);
  vec3 inv[BVH_PACKET];
  WoopRay ray[BVH_PACKET];
  for (int r = 0; r < BVH_PACKET; ++r) {
    inv[r] = safe_inverse(dir[r]);
    ray[r] = woop_setup(dir[r]);
    hit[r].t = valid[r] ? t_max : -inf;  // an invalid ray enters no box and hits no triangle
    hit[r].tri = BVH_NO_HIT;
    hit[r].u = 0.0;
    hit[r].v = 0.0;
  }
  uint stack[BVH_MAX_DEPTH + 1];  // entries (bvh_layout.h, "Stack entries") older than s3
  int sp = 0;
  uint top = 0u;                  // the entry being consumed; count 0: none
  uint s0 = 0u, s1 = 0u, s2 = 0u, s3 = 0u;  // the entries below it, s0 the newest; 0: none
  uint spill = 0u;                // an entry pushed out of s3, for the memory stack
  bool refill = false;            // the registers are empty and the memory stack is not
  uint node = 0u;
  bool alive = true;              // `node` is still to visit
  uint leaves = 0u;               // bit c: child c of the node last visited is a leaf a ray enters
  uvec4 leaf_first = uvec4(0u);   // that node's children and kinds
  uint leaf_kinds = 0u;
  for (;;) {
    while (alive && leaves == 0u && spill == 0u && !refill) {
      uvec4 w0 = bvh_node_texel(node, 0u);
      uvec4 child = bvh_node_texel(node, 1u);
      uvec4 qx = bvh_node_texel(node, 2u);  // qlo.x, qhi.x, qlo.y, qhi.y
      uvec4 qz = bvh_node_texel(node, 3u);  // qlo.z, qhi.z, kinds, 0
      vec3 origin = uintBitsToFloat(w0.xyz);
      vec3 step = vec3(uintBitsToFloat(bvh_byte_(w0.w, 0u) << 23), uintBitsToFloat(bvh_byte_(w0.w, 1u) << 23),
                       uintBitsToFloat(bvh_byte_(w0.w, 2u) << 23));
      float key[4];
      uint kids = 0u;  // inner children a ray enters
      for (uint c = 0u; c < 4u; ++c) {
        vec3 lo = vec3(bvh_plane(origin.x, step.x, bvh_byte_(qx.x, c)), bvh_plane(origin.y, step.y, bvh_byte_(qx.z, c)),
                       bvh_plane(origin.z, step.z, bvh_byte_(qz.x, c)));
        vec3 hi = vec3(bvh_plane(origin.x, step.x, bvh_byte_(qx.y, c)), bvh_plane(origin.y, step.y, bvh_byte_(qx.w, c)),
                       bvh_plane(origin.z, step.z, bvh_byte_(qz.y, c)));
        vec3 lo_rel = lo - org, hi_rel = hi - org;
        float tn = inf;  // the nearest entry among the rays that enter
        for (int r = 0; r < BVH_PACKET; ++r) {
          float tr;
          bool hr = box_hit_rel(lo_rel, hi_rel, inv[r], hit[r].t, tr);
          tn = hr && tr < tn ? tr : tn;
        }
        uint kind = bvh_byte_(qz.z, c);
        bool h = tn < inf && kind != BVH_EMPTY_CHILD;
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
      // Push `top` when this node leaves more than one child to visit; s3 falls out to `spill`.
      bool push = kids > 1u && bvh_entry_count_(top) != 0u;
      spill = push ? s3 : 0u;
      s3 = push ? s2 : s3;
      s2 = push ? s1 : s2;
      s1 = push ? s0 : s1;
      s0 = push ? top : s0;
      top = kids > 1u ? bvh_entry_(first, kids - 1u, v1 - first, v2 - first, v3 - first) : top;
      // No inner child entered: the next node comes from `top`, or from s0 when `top` is used up.
      bool pop = kids == 0u && bvh_entry_count_(top) == 0u;
      top = pop ? s0 : top;
      s0 = pop ? s1 : s0;
      s1 = pop ? s2 : s1;
      s2 = pop ? s3 : s2;
      s3 = pop ? 0u : s3;
      bool empty = bvh_entry_count_(top) == 0u;
      bool take = kids == 0u && !empty;
      refill = kids == 0u && empty && sp > 0;
      alive = kids > 0u || !empty || sp > 0;
      node = kids > 0u ? v0 : (take ? bvh_entry_next_(top) : node);
      top = take ? bvh_entry_pop_(top) : top;
    }
    if (spill != 0u) {
      stack[sp++] = spill;
      spill = 0u;
    }
    if (refill) {
      top = stack[--sp];
      node = bvh_entry_next_(top);
      top = bvh_entry_pop_(top);
      refill = false;
    }
    if (leaves == 0u && !alive) break;  // nothing to test and nothing left to visit
    // The triangles of the leaves met, one loop over all of them, each tested by every ray.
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
      vec3 a = p0 - org, b = p1 - org, c = p2 - org;
      bool done = any;
      for (int r = 0; r < BVH_PACKET; ++r) {
        float t, u, v;
        bool hr = woop_intersect_rel(ray[r], a, b, c, t_min, hit[r].t, t, u, v);
        hit[r].t = hr ? t : hit[r].t;
        hit[r].tri = hr ? cur : hit[r].tri;
        hit[r].u = hr ? u : hit[r].u;
        hit[r].v = hr ? v : hit[r].v;
        done = done && (hit[r].tri != BVH_NO_HIT || !valid[r]);
      }
      if (done) return;
      ++cur;
    }
    if (!alive) break;
  }
}

#if BVH_PACKET == 1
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
#endif

void bvh_closest_hit_packet(vec3 org, vec3 dir[BVH_PACKET], bool valid[BVH_PACKET], float t_min, float t_max,
                            out BvhHit hit[BVH_PACKET]) {
  bvh_trace_(org, dir, valid, t_min, t_max, false, hit);
}

#endif
