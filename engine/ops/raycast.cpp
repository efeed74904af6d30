// Ray casting (engine/ops/raycast.h): the CPU reference, BvhScene and the GPU Raycaster. The BVH's
// node and triangle arrays are RGBA32_UINT texel buffers, split into chunks where one binding
// cannot hold them; one RaycastParams and one dispatch per job, all jobs in one submission.
#include "engine/ops/raycast.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/shaders.h"

namespace vircam {

namespace shared::f32 {
#include "shaders/shared/raycast_layout.h"
}  // namespace shared::f32
using GpuRaycastParams = shared::f32::RaycastParams;
static_assert(sizeof(GpuRaycastParams) == 128);
static_assert(offsetof(GpuRaycastParams, r00) == 64);
static_assert(offsetof(GpuRaycastParams, t_min) == 112);
static_assert(offsetof(GpuRaycastParams, tile_row_stride) == 120);
static_assert(offsetof(GpuRaycastParams, pad1) == 124);

std::string_view DepthKindName(DepthKind k) { return k == DepthKind::Z ? "z" : "range"; }
std::optional<DepthKind> DepthKindFromName(std::string_view s) {
  if (s == "range") return DepthKind::Range;
  if (s == "z") return DepthKind::Z;
  return std::nullopt;
}

void RaycastOptions::Check() const {
  if (!(t_min >= 0.f)) throw std::invalid_argument("raycast: t_min must be >= 0");
  if (!(t_max > t_min)) throw std::invalid_argument("raycast: t_max must be > t_min");
}

namespace {

struct Frame {
  Eigen::Matrix3f world_from_cam;
  Eigen::Vector3f center;
};
Frame FrameOf(const RaycastJob& job) {
  const Eigen::Isometry3d w = job.cam_from_world.inverse();
  return {w.linear().cast<float>(), w.translation().cast<float>()};
}

RaycastResult MakeResult(int w, int h, const RaycastOptions& o) {
  RaycastResult r;
  r.depth = Image(w, h, 1, PixelType::F32);
  r.mask = Image(w, h, 1, PixelType::U8);
  r.triangle.assign(size_t(w) * h, kNoHit);
  if (o.want_barycentrics) r.barycentrics = Image(w, h, 2, PixelType::F32);
  if (o.want_normals) r.normals = Image(w, h, 3, PixelType::F32);
  return r;
}

GpuRaycastParams MakeParams(const RaycastJob& job, const RaycastOptions& o) {
  GpuRaycastParams p{};
  p.cam = job.camera.gpu_params();
  const Frame f = FrameOf(job);
  const Eigen::Matrix3f& r = f.world_from_cam;
  p.r00 = r(0, 0), p.r01 = r(0, 1), p.r02 = r(0, 2), p.cx = f.center.x();
  p.r10 = r(1, 0), p.r11 = r(1, 1), p.r12 = r(1, 2), p.cy = f.center.y();
  p.r20 = r(2, 0), p.r21 = r(2, 1), p.r22 = r(2, 2), p.cz = f.center.z();
  p.t_min = o.t_min;
  p.t_max = o.t_max;
  p.tile_row_stride = gpu::SpreadStride(gpu::DivUp(job.camera.height(), RAYCAST_TILE_Y));
  return p;
}

void CheckRays(std::span<const CastRay> rays) {
  for (size_t i = 0; i < rays.size(); ++i) {
    const CastRay& r = rays[i];
    const bool finite = std::isfinite(r.org[0]) && std::isfinite(r.org[1]) && std::isfinite(r.org[2]) &&
                        std::isfinite(r.dir[0]) && std::isfinite(r.dir[1]) && std::isfinite(r.dir[2]) &&
                        std::isfinite(r.t_min) && !std::isnan(r.t_max);
    if (!finite) throw std::invalid_argument("raycast: ray " + std::to_string(i) + " has a number that is not finite");
    if (!(r.t_min >= 0.f && r.t_max > r.t_min))
      throw std::invalid_argument("raycast: ray " + std::to_string(i) + ": needs 0 <= t_min < t_max");
  }
}

}  // namespace

std::vector<RayListHit> CastRaysCpu(const Bvh& bvh, std::span<const CastRay> rays) {
  CheckRays(rays);
  std::vector<RayListHit> out(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    const CastRay& r = rays[i];
    const std::optional<RayHit> h = Intersect(bvh, Eigen::Vector3f(r.org), Eigen::Vector3f(r.dir), r.t_min, r.t_max);
    if (h) out[i] = {h->t, h->triangle};
  }
  return out;
}

RaycastResult RaycastCpu(const Bvh& bvh, const RaycastJob& job, const RaycastOptions& o) {
  o.Check();
  const Camera& cam = job.camera;
  RaycastResult r = MakeResult(cam.width(), cam.height(), o);
  const Frame f = FrameOf(job);
  // The float camera math the kernel runs, with the same ray rotation (row . ray, in float).
  const shared::f32::CameraParams cp = cam.gpu_params();
  const GpuRaycastParams p = MakeParams(job, o);
  std::vector<uint32_t> leaf_of;  // mesh triangle -> its place in the BVH's array
  if (o.want_normals) {
    leaf_of.resize(bvh.triangles.size());
    for (size_t i = 0; i < bvh.triangles.size(); ++i) leaf_of[bvh.triangles[i].id] = uint32_t(i);
  }
  // The camera's model is chosen once per image: the loop is compiled for each model.
  shared::f32::cam_visit(cam.model_id(), [&](auto model) {
    using Model = decltype(model);
    for (int y = 0; y < cam.height(); ++y) {
      for (int x = 0; x < cam.width(); ++x) {
        shared::f32::real3 ray;
        if (!Model::unproject(cp, {float(x) + 0.5f, float(y) + 0.5f}, ray)) continue;
        const Eigen::Vector3f dir(p.r00 * ray.x + p.r01 * ray.y + p.r02 * ray.z, p.r10 * ray.x + p.r11 * ray.y + p.r12 * ray.z,
                                  p.r20 * ray.x + p.r21 * ray.y + p.r22 * ray.z);
        const std::optional<RayHit> h = Intersect(bvh, f.center, dir, o.t_min, o.t_max);
        if (!h) continue;
        const size_t i = size_t(y) * cam.width() + x;
        r.depth.at<float>(x, y, 0) = o.kind == DepthKind::Z ? h->t * ray.z : h->t;
        r.mask.at<uint8_t>(x, y, 0) = 255;
        r.triangle[i] = h->triangle;
        if (o.want_barycentrics) r.barycentrics.at<float>(x, y, 0) = h->u, r.barycentrics.at<float>(x, y, 1) = h->v;
        if (o.want_normals) {
          // The triangle as the BVH stores it (its vertex order), like the kernel.
          const shared::BvhTriangle& tr = bvh.triangles[leaf_of[h->triangle]];
          const Eigen::Vector3f a(tr.v0), b(tr.v1), c(tr.v2);
          Eigen::Vector3f n = (b - a).cross(c - a).normalized();
          if (n.dot(dir) > 0) n = -n;
          for (int k = 0; k < 3; ++k) r.normals.at<float>(x, y, k) = n[k];
        }
      }
    }
  });
  return r;
}

// ---- GPU ---------------------------------------------------------------------------------------

struct BvhScene::State {
  ChunkPlan node_plan, tri_plan;
  std::vector<gpu::Buffer> buffers;  // node chunks, then triangle chunks
  std::vector<gpu::BufferView> node_views, tri_views;
  uint64_t bytes = 0;
};

BvhScene::BvhScene() = default;
BvhScene::~BvhScene() = default;
BvhScene::BvhScene(BvhScene&&) noexcept = default;
BvhScene& BvhScene::operator=(BvhScene&&) noexcept = default;
uint32_t BvhScene::node_chunks() const { return state_ ? state_->node_plan.chunks : 0; }
uint32_t BvhScene::triangle_chunks() const { return state_ ? state_->tri_plan.chunks : 0; }
uint64_t BvhScene::device_bytes() const { return state_ ? state_->bytes : 0; }

BvhScene::BvhScene(gpu::Context& ctx, const Bvh& bvh, const RaycastSceneOptions& options) {
  if (bvh.nodes.empty() || bvh.triangles.empty()) throw std::invalid_argument("raycast: empty BVH");
  // The arrays are uniform texel buffers: a view may span maxTexelBufferElements texels (not the
  // smaller maxStorageBufferRange), and each chunk is one allocation.
  uint64_t limit = ctx.info().max_texel_buffer_elements * 16;
  if (ctx.info().max_memory_allocation_size > 0) limit = std::min(limit, ctx.info().max_memory_allocation_size);
  if (options.max_binding_bytes > 0) limit = std::min(limit, options.max_binding_bytes);
  CheckKernelNodeCount(bvh.nodes.size());
  auto state = std::make_unique<State>();
  state->node_plan = PlanChunks(bvh.nodes.size(), sizeof(shared::BvhNode), limit, "BVH nodes");
  state->tri_plan = PlanChunks(bvh.triangles.size(), sizeof(shared::BvhTriangle), limit, "BVH triangles");
  auto upload = [&](const auto& array, const ChunkPlan& plan, std::vector<gpu::BufferView>& views, const char* what) {
    using T = typename std::decay_t<decltype(array)>::value_type;
    static_assert(sizeof(T) % 16 == 0);
    for (uint32_t c = 0; c < plan.chunks; ++c) {
      const size_t first = size_t(c) * plan.elements_per_chunk();
      const size_t count = std::min<size_t>(plan.elements_per_chunk(), array.size() - first);
      const std::span<const std::byte> bytes = std::as_bytes(std::span(array.data() + first, count));
      state->buffers.emplace_back(ctx, gpu::BufferDesc{.size = bytes.size(),
                                                       .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                                                       .memory = gpu::MemoryUsage::DeviceLocal,
                                                       .name = std::string(what) + " " + std::to_string(c)});
      gpu::UploadToBuffer(ctx, state->buffers.back(), bytes);
      views.emplace_back(ctx, state->buffers.back(), VK_FORMAT_R32G32B32A32_UINT, 16);
      state->bytes += bytes.size();
    }
  };
  state->buffers.reserve(state->node_plan.chunks + state->tri_plan.chunks);
  upload(bvh.nodes, state->node_plan, state->node_views, "bvh nodes");
  upload(bvh.triangles, state->tri_plan, state->tri_views, "bvh triangles");
  state_ = std::move(state);
}

void BvhScene::AppendSpecialization(std::vector<std::pair<uint32_t, uint32_t>>& entries) const {
  if (!state_) throw std::logic_error("BvhScene: empty scene");
  // With one chunk the shift is never used; a fixed value keeps one pipeline for every such scene.
  const auto shift = [](const ChunkPlan& p) { return p.chunks > 1 ? p.shift : 31u; };
  entries.push_back({BVH_SPEC_NODE_CHUNKS, state_->node_plan.chunks});
  entries.push_back({BVH_SPEC_TRI_CHUNKS, state_->tri_plan.chunks});
  entries.push_back({BVH_SPEC_NODE_SHIFT, shift(state_->node_plan)});
  entries.push_back({BVH_SPEC_TRI_SHIFT, shift(state_->tri_plan)});
}

std::vector<std::pair<uint32_t, uint32_t>> BvhScene::specialization() const {
  std::vector<std::pair<uint32_t, uint32_t>> e;
  AppendSpecialization(e);
  return e;
}

void BvhScene::Bind(gpu::DescriptorSet& set, uint32_t first_binding) const {
  if (!state_) throw std::logic_error("BvhScene: empty scene");
  static_assert(BVH_BINDING_COUNT == 2 * BVH_MAX_CHUNKS);
  for (uint32_t c = 0; c < BVH_MAX_CHUNKS; ++c) {
    set.Bind(first_binding + c, state_->node_views[std::min<size_t>(c, state_->node_views.size() - 1)]);
    set.Bind(first_binding + BVH_MAX_CHUNKS + c, state_->tri_views[std::min<size_t>(c, state_->tri_views.size() - 1)]);
  }
}

struct Raycaster::Impl {
  gpu::Context& ctx;
  struct Key {
    int model, fov, kind, bary, normal;
    std::vector<std::pair<uint32_t, uint32_t>> bvh;  // the scene's specialization
    auto operator<=>(const Key&) const = default;
  };
  std::map<Key, gpu::ComputePipeline> pipelines;

  const gpu::ComputePipeline& Pipeline(const Key& key) {
    auto it = pipelines.find(key);
    if (it != pipelines.end()) return it->second;
    gpu::ComputePipelineDesc desc{
        .spirv = gpu::FindShader("raycast"),
        .uniform_buffers = 1,                    // 0: RaycastParams
        .texel_buffers = BVH_BINDING_COUNT,      // 1..16: the BVH (BvhScene::Bind)
        .storage_texel_buffers = 4,              // 17 depth, 18 triangle id, 19 barycentrics, 20 normal
        .push_constant_bytes = 0,
        .specialization = {{0, uint32_t(key.model)},
                           {1, uint32_t(key.fov)},
                           {2, uint32_t(key.kind)},
                           {5, uint32_t(key.bary)},
                           {6, uint32_t(key.normal)}},
        .name = "raycast",
    };
    desc.specialization.insert(desc.specialization.end(), key.bvh.begin(), key.bvh.end());
    return pipelines.emplace(key, gpu::ComputePipeline(ctx, desc)).first->second;
  }

  // shaders/raycast_rays.comp, one pipeline per BVH specialization.
  std::map<std::vector<std::pair<uint32_t, uint32_t>>, gpu::ComputePipeline> ray_list_pipelines;
  const gpu::ComputePipeline& RayListPipeline(const std::vector<std::pair<uint32_t, uint32_t>>& bvh_spec) {
    auto it = ray_list_pipelines.find(bvh_spec);
    if (it != ray_list_pipelines.end()) return it->second;
    gpu::ComputePipelineDesc desc{
        .spirv = gpu::FindShader("raycast_rays"),
        .texel_buffers = BVH_BINDING_COUNT + 1,  // 0..15: the BVH, 16: the rays
        .storage_texel_buffers = 1,              // 17: the hits
        .push_constant_bytes = sizeof(shared::RayListPush),
        .specialization = bvh_spec,
        .name = "raycast_rays",
    };
    return ray_list_pipelines.emplace(bvh_spec, gpu::ComputePipeline(ctx, desc)).first->second;
  }
};

Raycaster::Raycaster(gpu::Context& context) : impl_(std::make_unique<Impl>(Impl{context, {}, {}})) {}
Raycaster::~Raycaster() = default;
Raycaster::Raycaster(Raycaster&&) noexcept = default;
Raycaster& Raycaster::operator=(Raycaster&&) noexcept = default;

Raycaster::Scene Raycaster::Upload(const Bvh& bvh, const RaycastSceneOptions& options) {
  return BvhScene(impl_->ctx, bvh, options);
}

std::vector<RaycastResult> Raycaster::Run(const Scene& scene, std::span<const RaycastJob> jobs,
                                          const RaycastOptions& o) {
  o.Check();
  if (scene.empty()) throw std::invalid_argument("raycast: the scene was not uploaded");
  gpu::Context& ctx = impl_->ctx;
  const std::vector<std::pair<uint32_t, uint32_t>> bvh_spec = scene.specialization();
  for (size_t n = 0; n < jobs.size(); ++n) {
    const RaycastJob& j = jobs[n];
    const uint64_t px = uint64_t(j.camera.width()) * j.camera.height();
    gpu::RequireTexelBufferElements(ctx, px * 3, "depth output " + std::to_string(j.camera.width()) + "x" +
                                                     std::to_string(j.camera.height()));
    auto check = [&](std::span<std::byte> s, uint64_t bytes, bool wanted, const char* what) {
      if (s.empty()) return;
      if (!wanted) throw std::invalid_argument(std::string("raycast: job ") + std::to_string(n) + ": " + what +
                                               "_into given but " + what + " not asked for");
      if (s.size() != bytes)
        throw std::invalid_argument(std::string("raycast: job ") + std::to_string(n) + ": " + what + "_into has " +
                                    std::to_string(s.size()) + " bytes, the output " + std::to_string(bytes));
    };
    check(j.into.depth, px * 4, true, "depth");
    check(j.into.mask, px, true, "mask");
    check(j.into.triangle, px * 4, true, "triangle");
    check(j.into.barycentrics, px * 8, o.want_barycentrics, "barycentrics");
    check(j.into.normals, px * 12, o.want_normals, "normals");
  }
  std::vector<GpuRaycastParams> blocks;
  for (const RaycastJob& j : jobs) blocks.push_back(MakeParams(j, o));
  const gpu::UniformBlocks params = gpu::UploadUniformBlocks(ctx, std::span<const GpuRaycastParams>(blocks), "raycast params");
  gpu::Buffer dummy(ctx, {.size = 16, .usage = VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                          .memory = gpu::MemoryUsage::DeviceLocal, .name = "raycast unused output"});
  gpu::BufferView dummy_view(ctx, dummy, VK_FORMAT_R32_UINT, 4);

  // Per job: depth, triangle id, then optional barycentrics and normals.
  struct Out {
    gpu::OutputTexels depth, id, bary, normal;
    bool depth_in_place = false, id_in_place = false, bary_in_place = false, normal_in_place = false;
  };
  // An output into the caller's memory where the device can import it (written in place, not
  // downloaded), else a device buffer.
  auto output = [&](std::span<std::byte> into, uint64_t words, const std::string& name, bool& in_place) {
    if (std::optional<gpu::OutputTexels> t = gpu::ImportOutputTexels(ctx, into, words, name)) {
      in_place = true;
      return std::move(*t);
    }
    return gpu::MakeOutputTexels(ctx, words, name);
  };
  std::vector<Out> outs(jobs.size());
  gpu::DescriptorArena arena(ctx, uint32_t(std::max<size_t>(jobs.size(), 1)));
  std::vector<gpu::PixelJob> dispatches;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Camera& cam = jobs[j].camera;
    const uint64_t px = uint64_t(cam.width()) * cam.height();
    Out& out = outs[j];
    const std::string n = std::to_string(j);
    const RaycastInto& into = jobs[j].into;
    out.depth = output(into.depth, px, "raycast depth " + n, out.depth_in_place);
    out.id = output(into.triangle, px, "raycast triangle " + n, out.id_in_place);
    if (o.want_barycentrics) out.bary = output(into.barycentrics, 2 * px, "raycast barycentrics " + n, out.bary_in_place);
    if (o.want_normals) out.normal = output(into.normals, 3 * px, "raycast normals " + n, out.normal_in_place);
    const gpu::ComputePipeline& pipe = impl_->Pipeline({cam.model_id(), int(cam.fov_limit_deg().has_value()), int(o.kind),
                                                        int(o.want_barycentrics), int(o.want_normals), bvh_spec});
    gpu::DescriptorSet set = arena.Allocate(pipe);
    set.Bind(0, params.buffer, params.offset(j), sizeof(GpuRaycastParams));
    scene.Bind(set, 1);
    constexpr uint32_t kOut = 1 + BVH_BINDING_COUNT;  // after the BVH, as in raycast.comp
    set.Bind(kOut + 0, out.depth.view);
    set.Bind(kOut + 1, out.id.view);
    set.Bind(kOut + 2, o.want_barycentrics ? out.bary.view : dummy_view);
    set.Bind(kOut + 3, o.want_normals ? out.normal.view : dummy_view);
    dispatches.push_back({&pipe, set, uint32_t(cam.width()), uint32_t(cam.height())});
  }
  ctx.Submit([&](VkCommandBuffer cmd) { gpu::DispatchPixelJobs(cmd, dispatches, RAYCAST_TILE_X, RAYCAST_TILE_Y); });

  std::vector<RaycastResult> results;
  results.reserve(jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Camera& cam = jobs[j].camera;
    const RaycastInto& into = jobs[j].into;
    const size_t px = size_t(cam.width()) * cam.height();
    // The result's own arrays only for outputs that have no caller memory.
    RaycastResult r;
    if (into.depth.empty()) r.depth = Image(cam.width(), cam.height(), 1, PixelType::F32);
    if (into.mask.empty()) r.mask = Image(cam.width(), cam.height(), 1, PixelType::U8);
    if (into.triangle.empty()) r.triangle.resize(px);
    if (o.want_barycentrics && into.barycentrics.empty()) r.barycentrics = Image(cam.width(), cam.height(), 2, PixelType::F32);
    if (o.want_normals && into.normals.empty()) r.normals = Image(cam.width(), cam.height(), 3, PixelType::F32);
    const std::span<std::byte> tri = into.triangle.empty() ? std::as_writable_bytes(std::span(r.triangle)) : into.triangle;
    const std::span<std::byte> mask = into.mask.empty() ? std::span<std::byte>(r.mask.data) : into.mask;
    if (!outs[j].depth_in_place)
      gpu::DownloadFromBuffer(ctx, outs[j].depth.buffer, into.depth.empty() ? std::span<std::byte>(r.depth.data) : into.depth);
    if (!outs[j].id_in_place) gpu::DownloadFromBuffer(ctx, outs[j].id.buffer, tri);
    for (size_t i = 0; i < px; ++i) {
      uint32_t id;
      std::memcpy(&id, tri.data() + 4 * i, 4);  // caller memory need not be 4-byte aligned
      mask[i] = std::byte(id == kNoHit ? 0 : 255);
    }
    if (o.want_barycentrics && !outs[j].bary_in_place)
      gpu::DownloadFromBuffer(ctx, outs[j].bary.buffer, into.barycentrics.empty() ? std::span<std::byte>(r.barycentrics.data) : into.barycentrics);
    if (o.want_normals && !outs[j].normal_in_place)
      gpu::DownloadFromBuffer(ctx, outs[j].normal.buffer, into.normals.empty() ? std::span<std::byte>(r.normals.data) : into.normals);
    results.push_back(std::move(r));
  }
  return results;
}

std::vector<RayListHit> Raycaster::CastRays(const Scene& scene, std::span<const CastRay> rays) {
  if (scene.empty()) throw std::invalid_argument("raycast: the scene was not uploaded");
  CheckRays(rays);
  if (rays.empty()) return {};
  gpu::Context& ctx = impl_->ctx;
  gpu::RequireTexelBufferElements(ctx, uint64_t(rays.size()) * RAY_LIST_RAY_TEXELS, std::to_string(rays.size()) + " rays");
  const gpu::ComputePipeline& pipe = impl_->RayListPipeline(scene.specialization());
  gpu::Buffer in(ctx, {.size = rays.size_bytes(), .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                       .memory = gpu::MemoryUsage::DeviceLocal, .name = "ray list"});
  gpu::UploadToBuffer(ctx, in, std::as_bytes(rays));
  gpu::BufferView in_view(ctx, in, VK_FORMAT_R32G32B32A32_UINT, 16);
  const gpu::OutputTexels out = gpu::MakeOutputTexels(ctx, uint64_t(rays.size()) * RAY_LIST_RESULT_WORDS, "ray list hits");
  gpu::DescriptorArena arena(ctx, 1);
  gpu::DescriptorSet set = arena.Allocate(pipe);
  scene.Bind(set, 0);
  set.Bind(BVH_BINDING_COUNT, in_view);
  set.Bind(BVH_BINDING_COUNT + 1, out.view);
  // Rows of workgroups where one row (maxComputeWorkGroupCount[0], 65535 at least) cannot hold them.
  const uint64_t groups = (uint64_t(rays.size()) + RAY_LIST_GROUP - 1) / RAY_LIST_GROUP;
  const uint32_t gx = uint32_t(std::min<uint64_t>(groups, ctx.info().max_compute_workgroup_count[0]));
  const uint32_t gy = uint32_t((groups + gx - 1) / gx);
  const shared::RayListPush push{uint32_t(rays.size()), gx};
  ctx.Submit([&](VkCommandBuffer cmd) {
    gpu::Dispatch(cmd, pipe, set, push, gx, gy, 1);
    gpu::ComputeToDownloadBarrier(cmd);
  });
  std::vector<uint32_t> words(rays.size() * RAY_LIST_RESULT_WORDS);
  gpu::DownloadFromBuffer(ctx, out.buffer, std::as_writable_bytes(std::span(words)));
  std::vector<RayListHit> hits(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    std::memcpy(&hits[i].range, &words[2 * i], 4);
    hits[i].triangle = words[2 * i + 1];
  }
  return hits;
}

}  // namespace vircam
