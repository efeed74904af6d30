#pragma once
// Ray-mesh depth: for every pixel of a camera at a pose, the closest hit of its ray against a
// triangle mesh's BVH (engine/core/bvh.h).
//
// Conventions (docs/depth.md): the pixel's ray is the camera model's unproject of the pixel centre
// (i + 0.5, j + 0.5), a unit vector in the camera frame (x right, y down, z forward), taken to the
// world by the pose: origin = the camera centre, direction = world_from_cam's rotation times the
// ray. Depth is the range, the distance along the unit ray to the hit (DepthKind::Range), or its
// z in the camera frame (DepthKind::Z, = range * ray.z; negative behind the camera, for fisheyes
// beyond 180 degrees); 0 where nothing is hit or the camera has no ray (outside a fisheye's
// circle). The mask says which: 255 hit, 0 not.
//
// RaycastCpu is the reference (one pixel at a time, float, the very tests the kernel runs);
// Raycaster runs the kernel (shaders/raycast.comp) on batches of poses, one submission each.
//
// Ray lists (a spinning lidar's firings, each from its own pose): CastRays takes rays that each
// carry their own origin, unit direction and (t_min, t_max), and gives each one's range (0 on a
// miss) and mesh triangle (kNoHit on a miss); shaders/raycast_rays.comp on the GPU, CastRaysCpu
// (engine/core/bvh.h Intersect per ray) as its reference. The layout is
// shaders/shared/ray_list_layout.h.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "engine/core/bvh.h"
#include "engine/core/camera.h"
#include "engine/core/image.h"

namespace vircam {

namespace gpu {
class Context;
class DescriptorSet;
}

enum class DepthKind { Range = 0, Z = 1 };
std::string_view DepthKindName(DepthKind);
std::optional<DepthKind> DepthKindFromName(std::string_view);  // "range", "z"

struct RaycastOptions {
  DepthKind kind = DepthKind::Range;
  bool want_barycentrics = false;
  bool want_normals = false;
  float t_min = 0.f;       // hits at range <= t_min are ignored (metres)
  float t_max = INFINITY;  // and at range >= t_max
  void Check() const;      // throws std::invalid_argument
};

// Optional memory to download a job's outputs into instead of new arrays in its RaycastResult
// (which are then left empty), e.g. slices of a caller's batch array (the Python module's
// zero-copy path). Each is empty or exactly the output's bytes: width * height * 4 for depth and
// triangle (float, uint32), width * height for mask, * 8 for barycentrics, * 12 for normals.
// Raycaster::Run only; RaycastCpu ignores them.
struct RaycastInto {
  std::span<std::byte> depth, mask, triangle, barycentrics, normals;
};

struct RaycastJob {
  Camera camera;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  RaycastInto into = {};
};


struct RaycastResult {
  Image depth;                     // F32, 1 channel, metres
  Image mask;                      // U8, 1 channel: 255 where the ray hit
  std::vector<uint32_t> triangle;  // per pixel (row-major): the mesh triangle hit, or kNoHit
  Image barycentrics;              // F32, 2 channels (u, v of vertices 1, 2), if asked; 0 on a miss
  Image normals;                   // F32, 3 channels, world frame, facing the camera, if asked
};

RaycastResult RaycastCpu(const Bvh& bvh, const RaycastJob& job, const RaycastOptions& options = {});

// The reference of Raycaster::CastRays: Intersect per ray. Throws std::invalid_argument for a ray
// whose numbers are not finite (t_max may be INFINITY) or whose t_max <= t_min.
std::vector<RayListHit> CastRaysCpu(const Bvh& bvh, std::span<const CastRay> rays);

struct RaycastSceneOptions {
  // The most bytes one binding of the node or triangle array may hold; 0: the device's
  // texel-buffer limit (maxTexelBufferElements 16-byte texels, 2 GiB on lavapipe), or its
  // maxMemoryAllocationSize if smaller. Larger
  // arrays are split across up to BVH_MAX_CHUNKS buffers. Tests set it small.
  uint64_t max_binding_bytes = 0;
};

// A BVH on the device, uploaded once for many dispatches: the buffers that shaders/bvh_traverse.glsl
// reads, for any kernel that includes it (raycast.comp, a renderer, ...):
//   BvhScene scene(ctx, bvh);
//   desc.texel_buffers = ... + BVH_BINDING_COUNT;    // the BVH's bindings are texel buffers
//   desc.specialization = {...}; scene.AppendSpecialization(desc.specialization);
//   scene.Bind(set, BVH_BINDING);                     // the first binding, as the shader #defines it
// Move-only; destroy it before the Context. Throws std::runtime_error if the BVH needs more than
// BVH_MAX_CHUNKS bindings per array.
class BvhScene {
 public:
  BvhScene();
  BvhScene(gpu::Context& context, const Bvh& bvh, const RaycastSceneOptions& options = {});
  ~BvhScene();
  BvhScene(BvhScene&&) noexcept;
  BvhScene& operator=(BvhScene&&) noexcept;
  bool empty() const { return state_ == nullptr; }
  uint32_t node_chunks() const;
  uint32_t triangle_chunks() const;
  uint64_t device_bytes() const;

  // The specialization constants BVH_SPEC_NODE_CHUNKS .. BVH_SPEC_TRI_SHIFT (ids 100..103) as
  // (constant_id, value) pairs; they also belong in a pipeline cache's key.
  std::vector<std::pair<uint32_t, uint32_t>> specialization() const;
  void AppendSpecialization(std::vector<std::pair<uint32_t, uint32_t>>& entries) const;
  // Points bindings first_binding .. first_binding + BVH_BINDING_COUNT - 1 of `set` at the
  // node and triangle chunks (unused chunk bindings repeat the last chunk). Throws
  // std::logic_error on an empty scene.
  void Bind(gpu::DescriptorSet& set, uint32_t first_binding) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// GPU ray casting on a vircam::gpu::Context. Not thread-safe: one Raycaster per thread.
class Raycaster {
 public:
  explicit Raycaster(gpu::Context& context);
  ~Raycaster();
  Raycaster(Raycaster&&) noexcept;
  Raycaster& operator=(Raycaster&&) noexcept;

  // A BVH on the device, uploaded once for many Run calls (BvhScene(context, bvh, options)).
  using Scene = BvhScene;
  Scene Upload(const Bvh& bvh, const RaycastSceneOptions& options = {});

  // Every job in one submission; results in job order. Throws std::invalid_argument for bad
  // options or a RaycastInto span of the wrong size.
  std::vector<RaycastResult> Run(const Scene& scene, std::span<const RaycastJob> jobs, const RaycastOptions& options = {});

  // The closest hit of every ray of the list, in one submission (CastRaysCpu is its reference;
  // the same checks). Throws std::runtime_error when the list needs more texels than the device's
  // maxTexelBufferElements (2 per ray: 64 M rays on lavapipe).
  std::vector<RayListHit> CastRays(const Scene& scene, std::span<const CastRay> rays);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vircam
