// shaders/bvh_traverse.glsl's API (closest hit, any hit, triangle data; the packet query) run by
// test kernels (shaders/bvh_query_test.comp, bvh_packet_test.comp) on a BvhScene, against the CPU
// traversal (engine/core/bvh.h Intersect, AnyHit) and the BVH's arrays, for one binding and for
// chunked scenes.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>

#include "engine/gpu/buffer.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/shaders.h"
#include "engine/ops/raycast.h"
#include "tests/support/gpu_fixture.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::GpuTest;

struct Ray {
  Eigen::Vector3f org, dir;
  float t_min, t_max;
};

Mesh RandomSoup(int n, uint64_t seed) { return testing::RandomTriangleSoup(n, seed, 0.6f); }

// Runs a test kernel with bvh_query_test.comp's bindings (the BVH, an RGBA32 input texel buffer,
// an R32 output) for `count` invocations in workgroups of `local_size`, `out_words` words out.
std::vector<uint32_t> RunTestKernel(gpu::Context& ctx, const BvhScene& scene, const char* kernel, uint32_t local_size,
                                    const std::vector<uint32_t>& in, uint32_t count, size_t out_words) {
  gpu::Buffer in_buf(ctx, {.size = in.size() * 4, .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, .name = "in"});
  gpu::UploadToBuffer(ctx, in_buf, std::as_bytes(std::span(in)));
  gpu::BufferView in_view(ctx, in_buf, VK_FORMAT_R32G32B32A32_UINT, 16);
  gpu::Buffer out_buf(ctx, {.size = out_words * 4, .usage = VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT, .name = "out"});
  gpu::BufferView out_view(ctx, out_buf, VK_FORMAT_R32_UINT, 4);
  gpu::ComputePipeline pipe(ctx, {.spirv = gpu::FindShader(kernel),
                                  .texel_buffers = BVH_BINDING_COUNT + 1,
                                  .storage_texel_buffers = 1,
                                  .push_constant_bytes = 4,
                                  .specialization = scene.specialization(),
                                  .name = kernel});
  gpu::DescriptorArena arena(ctx, 1);
  gpu::DescriptorSet set = arena.Allocate(pipe);
  scene.Bind(set, 0);
  set.Bind(BVH_BINDING_COUNT, in_view);
  set.Bind(BVH_BINDING_COUNT + 1, out_view);
  ctx.Submit([&](VkCommandBuffer cmd) {
    gpu::Dispatch(cmd, pipe, set, count, gpu::DivUp(count, local_size), 1, 1);
    gpu::ComputeToDownloadBarrier(cmd);
  });
  std::vector<uint32_t> out(out_words);
  gpu::DownloadFromBuffer(ctx, out_buf, std::as_writable_bytes(std::span(out)));
  return out;
}

// 16 words per ray, as bvh_query_test.comp writes them.
std::vector<uint32_t> RunQueries(gpu::Context& ctx, const BvhScene& scene, const std::vector<Ray>& rays) {
  std::vector<uint32_t> in(rays.size() * 8);
  for (size_t i = 0; i < rays.size(); ++i) {
    const Ray& r = rays[i];
    const float words[8] = {r.org.x(), r.org.y(), r.org.z(), r.t_min, r.dir.x(), r.dir.y(), r.dir.z(), r.t_max};
    std::memcpy(&in[8 * i], words, sizeof words);
  }
  return RunTestKernel(ctx, scene, "bvh_query_test", 64, in, uint32_t(rays.size()), rays.size() * 16);
}

class BvhTraverse : public GpuTest {};

// Every query against its CPU counterpart: identical hit/miss for closest and any hit, t to 1e-5
// relative, the same triangle with its mesh index and vertices, barycentrics to 1e-5. Segments of
// random length so that hits and misses both occur often; once with the arrays in one binding,
// once split into several chunks.
TEST_F(BvhTraverse, QueriesEqualTheCpuTraversal) {
  const Mesh mesh = RandomSoup(3000, 21);
  const Bvh bvh = BuildBvh(mesh);
  std::mt19937_64 rng(3);
  std::normal_distribution<float> g;
  std::uniform_real_distribution<float> len(0.f, 8.f);
  std::vector<Ray> rays;
  for (int i = 0; i < 4096; ++i) {
    const Eigen::Vector3f o(g(rng) * 3, g(rng) * 3, g(rng) * 3);
    const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    const float t_min = i % 2 ? 0.f : 0.2f;
    rays.push_back({o, d, t_min, i % 7 == 0 ? INFINITY : t_min + len(rng)});
  }
  for (uint64_t max_binding : {uint64_t(0), uint64_t(32768)}) {
    const BvhScene scene(ctx(), bvh, {.max_binding_bytes = max_binding});
    if (max_binding > 0) {
      ASSERT_GT(scene.node_chunks(), 1u);
      ASSERT_GT(scene.triangle_chunks(), 1u);
    }
    const std::vector<uint32_t> out = RunQueries(ctx(), scene, rays);
    int closest_hits = 0, any_misses = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const Ray& r = rays[i];
      const uint32_t* w = &out[16 * i];
      const auto f = [&](int k) { return std::bit_cast<float>(w[k]); };
      const std::optional<RayHit> cpu = Intersect(bvh, r.org, r.dir, r.t_min, r.t_max);
      const bool cpu_any = AnyHit(bvh, r.org, r.dir, r.t_min, r.t_max);
      ASSERT_EQ(w[0] == 1, cpu.has_value()) << "ray " << i << " max_binding " << max_binding;
      ASSERT_EQ(w[5] == 1, cpu_any) << "ray " << i;
      ASSERT_EQ(cpu_any, cpu.has_value()) << "ray " << i;
      any_misses += !cpu_any;
      if (!cpu) continue;
      ++closest_hits;
      EXPECT_NEAR(f(1), cpu->t, 1e-5f * cpu->t) << "ray " << i;
      const uint32_t tri = w[2];
      ASSERT_LT(tri, bvh.triangles.size());
      const shared::BvhTriangle& bt = bvh.triangles[tri];
      EXPECT_EQ(w[6], bt.id);
      EXPECT_EQ(bt.id, cpu->triangle) << "ray " << i;
      EXPECT_NEAR(f(3), cpu->u, 1e-5f);
      EXPECT_NEAR(f(4), cpu->v, 1e-5f);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(f(7 + k), bt.v0[k]);
        EXPECT_EQ(f(10 + k), bt.v1[k]);
        EXPECT_EQ(f(13 + k), bt.v2[k]);
      }
      // the mesh's own triangle, through the mesh index
      EXPECT_EQ(f(7), mesh.positions[mesh.triangles[bt.id][0]].x());
    }
    EXPECT_GT(closest_hits, 1000);
    EXPECT_GT(any_misses, 1000);
  }
}

// The packet query (bvh_closest_hit_packet, 8 rays from one origin, bvh_packet_test.comp) against
// the CPU traversal of each ray alone: identical hit/miss, t to 1e-5 relative, the same triangle,
// barycentrics to 1e-5; rays marked invalid get no hit. Packets of every kind: nearly parallel
// rays (a camera's neighbouring pixels), rays in all directions (each to its own subtree), with
// segments of random length and some invalid rays; in one binding and split into chunks.
TEST_F(BvhTraverse, PacketQueryEqualsTheCpuTraversalOfEachRay) {
  const Mesh mesh = RandomSoup(3000, 22);
  const Bvh bvh = BuildBvh(mesh);
  constexpr int kPacket = 8;
  std::mt19937_64 rng(4);
  std::normal_distribution<float> g;
  std::uniform_real_distribution<float> len(0.f, 8.f), u(0.f, 1.f);
  struct Packet {
    Eigen::Vector3f org;
    float t_min, t_max;
    Eigen::Vector3f dir[kPacket];
    bool valid[kPacket];
  };
  std::vector<Packet> packets(512);
  for (size_t i = 0; i < packets.size(); ++i) {
    Packet& p = packets[i];
    p.org = Eigen::Vector3f(g(rng) * 3, g(rng) * 3, g(rng) * 3);
    p.t_min = i % 2 ? 0.f : 0.2f;
    p.t_max = i % 5 == 0 ? INFINITY : p.t_min + len(rng);
    const Eigen::Vector3f base = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    const float spread = i % 3 == 0 ? 10.f : (i % 3 == 1 ? 0.02f : 0.2f);  // all directions, pixels, a wide tile
    for (int r = 0; r < kPacket; ++r) {
      p.dir[r] = (base + spread * Eigen::Vector3f(g(rng), g(rng), g(rng))).normalized();
      p.valid[r] = u(rng) > 0.1f;
    }
  }
  std::vector<uint32_t> in(packets.size() * 40, 0u);
  for (size_t i = 0; i < packets.size(); ++i) {
    const Packet& p = packets[i];
    uint32_t* w = &in[40 * i];
    const float head[5] = {p.org.x(), p.org.y(), p.org.z(), p.t_min, p.t_max};
    std::memcpy(w, head, sizeof head);
    for (int r = 0; r < kPacket; ++r) {
      const float d[3] = {p.dir[r].x(), p.dir[r].y(), p.dir[r].z()};
      std::memcpy(&w[8 + 4 * r], d, sizeof d);
      w[8 + 4 * r + 3] = p.valid[r] ? 1u : 0u;
    }
  }
  for (uint64_t max_binding : {uint64_t(0), uint64_t(32768)}) {
    const BvhScene scene(ctx(), bvh, {.max_binding_bytes = max_binding});
    const std::vector<uint32_t> out = RunTestKernel(ctx(), scene, "bvh_packet_test", 8, in, uint32_t(packets.size()),
                                                    packets.size() * kPacket * 8);
    int hits = 0, misses = 0, invalid = 0;
    for (size_t i = 0; i < packets.size(); ++i)
      for (int r = 0; r < kPacket; ++r) {
        const Packet& p = packets[i];
        const uint32_t* w = &out[8 * (kPacket * i + r)];
        const auto f = [&](int k) { return std::bit_cast<float>(w[k]); };
        const std::string what = "packet " + std::to_string(i) + " ray " + std::to_string(r);
        if (!p.valid[r]) {
          EXPECT_EQ(w[0], 0u) << what;
          EXPECT_EQ(w[2], 0xffffffffu) << what;
          ++invalid;
          continue;
        }
        const std::optional<RayHit> cpu = Intersect(bvh, p.org, p.dir[r], p.t_min, p.t_max);
        ASSERT_EQ(w[0] == 1, cpu.has_value()) << what << " max_binding " << max_binding;
        if (!cpu) {
          ++misses;
          continue;
        }
        ++hits;
        EXPECT_NEAR(f(1), cpu->t, 1e-5f * cpu->t) << what;
        ASSERT_LT(w[2], bvh.triangles.size()) << what;
        EXPECT_EQ(bvh.triangles[w[2]].id, cpu->triangle) << what;
        EXPECT_NEAR(f(3), cpu->u, 1e-5f) << what;
        EXPECT_NEAR(f(4), cpu->v, 1e-5f) << what;
      }
    EXPECT_GT(hits, 1000);
    EXPECT_GT(misses, 1000);
    EXPECT_GT(invalid, 200);
  }
}

}  // namespace
}  // namespace vircam
