#pragma once
// Bounding volume hierarchy over a Mesh's triangles, ready to upload (madmann91/bvh's style: flat
// POD arrays, the layout in shaders/shared/bvh_layout.h), and the CPU reference traversal that the
// GPU kernel (engine/ops/raycast.h) is tested against.
//
// Build: top-down binned SAH (BvhBuildOptions::bins bins along each axis of the centroid bounds),
// subtrees built in parallel on `threads` threads. A node becomes a leaf when SAH says a leaf is
// cheaper and it holds at most max_leaf_size triangles. The binary tree is then flattened into
// 4-wide nodes with 8-bit child boxes (shaders/shared/bvh_layout.h). Below depth kSahDepthLimit splits are at
// the object median, so the depth stays below BVH_MAX_DEPTH (the kernel's stack) for any mesh of
// up to 2^32 triangles. The same mesh and options always give the same arrays, whatever the
// thread count.
//
// Traversal (Intersect: closest hit; AnyHit: stop at the first), near child first, the watertight
// ray-triangle test and the conservative slab test of shaders/shared/bvh_math.h, in float,
// exactly as the kernel's include (shaders/bvh_traverse.glsl) runs them.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/core/mesh.h"
#include "engine/core/shared_math.h"

namespace vircam {

namespace shared {
#include "shaders/shared/bvh_layout.h"
#include "shaders/shared/ray_list_layout.h"
}  // namespace shared
static_assert(sizeof(shared::BvhNode) == 16 * BVH_NODE_TEXELS);
static_assert(offsetof(shared::BvhNode, child) == 16 && offsetof(shared::BvhNode, qlo_x) == 32 &&
              offsetof(shared::BvhNode, kinds) == 56);
static_assert(sizeof(shared::BvhTriangle) == 16 * BVH_TRIANGLE_TEXELS);
static_assert(offsetof(shared::BvhTriangle, v1) == 16 && offsetof(shared::BvhTriangle, v2) == 32);

// A ray of a list cast whole (engine/ops/raycast.h CastRays, a lidar's firings): origin, unit
// direction and range limits, in the GPU's layout.
using CastRay = shared::CastRay;
static_assert(sizeof(CastRay) == 16 * RAY_LIST_RAY_TEXELS);

// A hit mesh triangle's index, or kNoHit.
constexpr uint32_t kNoHit = 0xffffffffu;
// One ray of a list: its range (metres along its unit direction; 0 on a miss) and the mesh
// triangle hit (kNoHit on a miss).
struct RayListHit {
  float range = 0;
  uint32_t triangle = kNoHit;
};

struct BvhBuildOptions {
  int max_leaf_size = 4;  // 1..64
  // SAH cost of a traversal step relative to one triangle test (a binary split costs this much).
  float traversal_cost = 1.f;  // > 0, <= 1000
  int bins = 16;          // 2..256
  int threads = 2;        // >= 1
  // Throws std::invalid_argument saying what is out of range.
  void Check() const;
};

struct Bvh {
  std::vector<shared::BvhNode> nodes;          // node 0 is the root
  std::vector<shared::BvhTriangle> triangles;  // in leaf order; .id is the mesh's triangle index
  int depth = 0;                               // binary tree: nodes on the longest root-to-leaf path
  double build_seconds = 0;
  size_t node_bytes() const { return nodes.size() * sizeof(shared::BvhNode); }
  size_t triangle_bytes() const { return triangles.size() * sizeof(shared::BvhTriangle); }
};

// Throws std::invalid_argument for a mesh without triangles or bad options.
Bvh BuildBvh(const Mesh& mesh, const BvhBuildOptions& options = {});

struct RayHit {
  float t = 0;           // distance along the unit direction
  uint32_t triangle = 0; // index in the mesh
  float u = 0, v = 0;    // barycentrics of the triangle's vertices 1 and 2
};

// Closest hit of the ray org + t dir, t in (t_min, t_max); `dir` must be unit length for t to be
// the range. std::nullopt when nothing is hit.
std::optional<RayHit> Intersect(const Bvh& bvh, const Eigen::Vector3f& org, const Eigen::Vector3f& dir,
                                float t_min = 0.f, float t_max = INFINITY);
// Whether anything is hit with t in (t_min, t_max) (shadow rays): stops at the first triangle
// hit, so it costs at most what Intersect does. The CPU side of bvh_any_hit.
bool AnyHit(const Bvh& bvh, const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float t_min = 0.f,
            float t_max = INFINITY);

// How an array of `count` elements of `element_bytes` is split into bindings of at most
// `max_binding_bytes`: chunks of 2^shift elements (a power of two, so the kernel splits an index
// with a shift and a mask). Throws std::runtime_error naming `what` if one element does not fit or
// more than BVH_MAX_CHUNKS chunks would be needed.
struct ChunkPlan {
  uint32_t shift = 0;   // log2 of the elements per chunk
  uint32_t chunks = 1;  // >= 1
  uint64_t elements_per_chunk() const { return uint64_t(1) << shift; }
};
ChunkPlan PlanChunks(uint64_t count, uint64_t element_bytes, uint64_t max_binding_bytes, const std::string& what);

// The kernel's stack entries name a node in 24 bits (shaders/shared/bvh_layout.h, "Stack
// entries"): throws std::runtime_error for a BVH of more than BVH_MAX_NODES (2^24) nodes, about
// 66 M triangles with the default options (the depth benchmark's scene: 3.96 triangles per node).
void CheckKernelNodeCount(uint64_t nodes);

}  // namespace vircam
