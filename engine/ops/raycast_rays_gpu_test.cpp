// Raycaster::CastRays (shaders/raycast_rays.comp) against its CPU reference CastRaysCpu
// (engine/core/bvh.h Intersect per ray): rays with their own origins, directions and limits, in
// one binding and in chunked scenes, and a list longer than one row of workgroups.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/ops/raycast.h"
#include "tests/support/gpu_fixture.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::GpuTest;

std::vector<CastRay> RandomRays(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g;
  std::uniform_real_distribution<float> len(0.f, 8.f);
  std::vector<CastRay> rays(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f o(g(rng) * 3, g(rng) * 3, g(rng) * 3);
    const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    const float t_min = i % 2 ? 0.f : 0.2f;
    rays[i] = {{o.x(), o.y(), o.z()}, t_min, {d.x(), d.y(), d.z()}, i % 7 == 0 ? INFINITY : t_min + len(rng)};
  }
  return rays;
}

class RayList : public GpuTest {};

// Same hit or miss and the same mesh triangle for every ray, range to 1e-5 relative (the same
// float tests; only the compiler's rounding may differ); both hits and misses occur often.
TEST_F(RayList, HitsEqualTheCpuReference) {
  const Mesh mesh = testing::RandomTriangleSoup(3000, 21, 0.6f);
  const Bvh bvh = BuildBvh(mesh);
  const std::vector<CastRay> rays = RandomRays(5000, 4);
  const std::vector<RayListHit> cpu = CastRaysCpu(bvh, rays);
  Raycaster rc(ctx());
  for (uint64_t max_binding : {uint64_t(0), uint64_t(32768)}) {
    const Raycaster::Scene scene = rc.Upload(bvh, {.max_binding_bytes = max_binding});
    if (max_binding > 0) {
      ASSERT_GT(scene.node_chunks(), 1u);
    }
    const std::vector<RayListHit> gpu = rc.CastRays(scene, rays);
    ASSERT_EQ(gpu.size(), rays.size());
    int hits = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      ASSERT_EQ(gpu[i].triangle, cpu[i].triangle) << "ray " << i << " max_binding " << max_binding;
      if (cpu[i].triangle == kNoHit) {
        EXPECT_EQ(gpu[i].range, 0.f);
        continue;
      }
      ++hits;
      EXPECT_NEAR(gpu[i].range, cpu[i].range, 1e-5f * cpu[i].range) << "ray " << i;
    }
    EXPECT_GT(hits, 500);
    EXPECT_LT(hits, 4500);
  }
}

// A unit cube around the origin: every ray from the centre hits a face at 0.5 / max |dir_k|, for
// 70 000 rays (1094 workgroups); an empty list gives nothing; a NaN is refused by both sides.
TEST_F(RayList, AnalyticRangesAndEmptyAndBadLists) {
  const Mesh cube = MakeBox(Eigen::Vector3f::Constant(-0.5f), Eigen::Vector3f::Constant(0.5f));
  const Bvh bvh = BuildBvh(cube);
  Raycaster rc(ctx());
  const Raycaster::Scene scene = rc.Upload(bvh);
  std::mt19937_64 rng(9);
  std::normal_distribution<float> g;
  std::vector<CastRay> rays(70000);
  for (CastRay& r : rays) {
    const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    r = {{0, 0, 0}, 0.f, {d.x(), d.y(), d.z()}, INFINITY};
  }
  const std::vector<RayListHit> hits = rc.CastRays(scene, rays);
  for (size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3f d(rays[i].dir);
    ASSERT_NE(hits[i].triangle, kNoHit) << i;
    EXPECT_NEAR(hits[i].range, 0.5f / d.cwiseAbs().maxCoeff(), 2e-6f) << i;
  }
  EXPECT_TRUE(rc.CastRays(scene, {}).empty());
  rays[3].dir[1] = NAN;
  EXPECT_THROW(rc.CastRays(scene, rays), std::invalid_argument);
  EXPECT_THROW(CastRaysCpu(bvh, rays), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
