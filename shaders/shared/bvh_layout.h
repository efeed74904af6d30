// GPU layout of the BVH (engine/core/bvh.h builds it, shaders/bvh_traverse.glsl traverses it). Both
// arrays are read by the kernel as RGBA32_UINT texel buffers (texel buffers are vector loads on
// CPU drivers, storage buffers a loop over lanes); floats are stored as their bits.
//
// Node (BVH4: four children per node, their boxes quantised to 8 bits per plane on a grid of the
// node's own, so one node of 4 texels decides four children; Ylitie, Karras and Laine 2017 do the
// same for 8), 16 words:
//   w0..2  grid origin xyz (floats)     w3  grid exponents: byte k = the biased float exponent of
//                                           axis k's grid step (step = 2^(byte - 127)); byte 3 = 0
//   w4..7  child c's index: an inner node's node index, a leaf's first triangle
//   w8  qlo.x  w9  qhi.x  w10 qlo.y  w11 qhi.y  w12 qlo.z  w13 qhi.z: byte c = child c's plane q,
//          the plane at origin + q * step (the builder checks the float sum lies outside the box)
//   w14    byte c: child c's kind: 0 inner node, 1..254 a leaf of that many triangles
//          [index, index + count), BVH_EMPTY_CHILD an unused slot       w15  0
// Node 0 is the root; a mesh that is one leaf has it as the root's only child. A node's inner
// children are consecutive nodes (in slot order), so the kernel's stack entries can name them by
// the first one's index and small offsets.
// Stack entries (shaders/bvh_traverse.glsl): the inner children of one node still to visit,
// first << 8 | count << 6 | o1 | o2 << 2 | o3 << 4: node first + o1 is next, then first + o2, ...
// (count 1..3; 0: no entry). So the kernel addresses at most BVH_MAX_NODES nodes.
// Triangle (in leaf order), 3 texels: (v0 xyz, original triangle index), (v1 xyz, 0), (v2 xyz, 0).
//
// Arrays larger than one binding may hold are split into up to BVH_MAX_CHUNKS buffers of
// 2^chunk_shift elements each (engine/core/bvh.h PlanChunks); element i is element
// i & (2^shift - 1) of chunk i >> shift.
#ifndef VIRCAM_BVH_LAYOUT_H
#define VIRCAM_BVH_LAYOUT_H

#define BVH_NODE_TEXELS 4
#define BVH_TRIANGLE_TEXELS 3
#define BVH_MAX_CHUNKS 8
// What a shader including shaders/bvh_traverse.glsl gives the BVH: BVH_BINDING_COUNT uniform
// texel buffer bindings from its BVH_BINDING on (node chunks, then triangle chunks), and four
// specialization constants with these ids (chunk counts and log2 chunk sizes). C++ binds and
// specializes them with vircam::BvhScene (engine/ops/raycast.h).
#define BVH_BINDING_COUNT (2 * BVH_MAX_CHUNKS)
#define BVH_SPEC_NODE_CHUNKS 100
#define BVH_SPEC_TRI_CHUNKS 101
#define BVH_SPEC_NODE_SHIFT 102
#define BVH_SPEC_TRI_SHIFT 103
// The build keeps the tree's depth below BVH_MAX_DEPTH (SAH splits down to a depth limit, then
// median splits, which halve). The kernel's stack holds at most one entry per level (BVH_MAX_DEPTH
// + 1); the CPU reference's pushes up to 3 nodes per level.
#define BVH_MAX_DEPTH 62
#define BVH_STACK_SIZE (3 * BVH_MAX_DEPTH + 2)  // the CPU reference's stack (one node per entry)
#define BVH_MAX_NODES (1u << 24)
#define BVH_WIDTH 4
#define BVH_EMPTY_CHILD 255u

#ifdef __cplusplus
struct BvhNode {
  float origin[3];
  uint32_t exponents;  // byte k: axis k's biased exponent
  uint32_t child[4];
  uint32_t qlo_x, qhi_x, qlo_y, qhi_y, qlo_z, qhi_z;  // byte c: child c
  uint32_t kinds;      // byte c: 0 inner, 1..254 leaf triangle count, 255 empty
  uint32_t pad;
};
struct BvhTriangle {
  float v0[3];
  uint32_t id;  // index in the input mesh
  float v1[3];
  uint32_t pad1;
  float v2[3];
  uint32_t pad2;
};
#endif

#endif
