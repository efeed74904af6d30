// GPU layout of the BVH (engine/core/bvh.h builds it, shaders/bvh_traverse.glsl traverses it). Both
// arrays are read by the kernel as RGBA32_UINT texel buffers (texel buffers are vector loads on
// CPU drivers, storage buffers a loop over lanes); floats are stored as their bits.
//
// Node (BVH2, both children's boxes stored in the parent, so one fetch decides both), 4 texels:
//   t0 = (child 0 box min xyz, child 0 index)   t1 = (child 0 box max xyz, child 0 triangle count)
//   t2 = (child 1 box min xyz, child 1 index)   t3 = (child 1 box max xyz, child 1 triangle count)
// A child with count 0 is an inner node (index = its node); count > 0 is a leaf holding triangles
// [index, index + count). Node 0 is the root; a mesh that is one leaf has it as both children.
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
// Traversal stack entries: the build keeps the tree's depth below this (SAH splits down to a
// depth limit, then median splits, which halve).
#define BVH_STACK_SIZE 64
#define BVH_MAX_DEPTH 62

#ifdef __cplusplus
struct BvhNode {
  float lo0[3];
  uint32_t index0;
  float hi0[3];
  uint32_t count0;
  float lo1[3];
  uint32_t index1;
  float hi1[3];
  uint32_t count1;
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
