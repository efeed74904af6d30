#include "engine/core/bvh.h"

#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <random>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace s = shared::f32;

// Closest hit by testing every triangle: the reference the BVH must agree with exactly.
std::optional<RayHit> BruteForce(const Mesh& m, const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  const s::real3 org(o.x(), o.y(), o.z()), dir(d.x(), d.y(), d.z());
  const s::WoopRay ray = s::woop_setup(dir);
  std::optional<RayHit> best;
  float t_max = INFINITY;
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    auto P = [&](int k) {
      const auto& p = m.positions[m.triangles[i][k]];
      return s::real3(p.x(), p.y(), p.z());
    };
    float t, u, v;
    if (s::woop_intersect(ray, org, P(0), P(1), P(2), 0.f, t_max, t, u, v)) {
      t_max = t;
      best = RayHit{t, uint32_t(i), u, v};
    }
  }
  return best;
}

Mesh RandomSoup(int n, uint64_t seed) { return testing::RandomTriangleSoup(n, seed, 0.5f); }

TEST(Bvh, ClosestHitEqualsBruteForce) {
  const Mesh m = RandomSoup(3000, 7);
  for (int leaf : {1, 4, 8}) {
    const Bvh bvh = BuildBvh(m, {.max_leaf_size = leaf});
    EXPECT_LE(bvh.depth, BVH_MAX_DEPTH);
    std::mt19937_64 rng(11);
    std::normal_distribution<float> g;
    int hits = 0;
    for (int r = 0; r < 1500; ++r) {
      const Eigen::Vector3f o(g(rng) * 3, g(rng) * 3, g(rng) * 3);
      const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
      const auto a = Intersect(bvh, o, d);
      const auto b = BruteForce(m, o, d);
      ASSERT_EQ(a.has_value(), b.has_value()) << "ray " << r;
      if (!a) continue;
      ++hits;
      EXPECT_EQ(a->t, b->t) << "ray " << r;
      EXPECT_EQ(a->triangle, b->triangle) << "ray " << r;
      EXPECT_EQ(a->u, b->u);
    }
    EXPECT_GT(hits, 500);  // the test says something
  }
}

// Any hit against brute force over segments: hit iff some triangle has t in (t_min, t_max), with
// segments of random length so both answers occur often.
TEST(Bvh, AnyHitEqualsBruteForceOverSegments) {
  const Mesh m = RandomSoup(3000, 5);
  for (int leaf : {1, 4}) {
    const Bvh bvh = BuildBvh(m, {.max_leaf_size = leaf});
    std::mt19937_64 rng(13);
    std::normal_distribution<float> g;
    std::uniform_real_distribution<float> len(0.f, 6.f);
    int hits = 0, misses = 0;
    for (int r = 0; r < 2000; ++r) {
      const Eigen::Vector3f o(g(rng) * 3, g(rng) * 3, g(rng) * 3);
      const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
      const float t_min = 0.1f, t_max = len(rng) + t_min;
      bool expected = false;  // some triangle hit in (t_min, t_max), by testing every one
      const s::real3 org(o.x(), o.y(), o.z()), dir(d.x(), d.y(), d.z());
      const s::WoopRay ray = s::woop_setup(dir);
      for (size_t i = 0; i < m.triangles.size() && !expected; ++i) {
        auto P = [&](int k) {
          const auto& p = m.positions[m.triangles[i][k]];
          return s::real3(p.x(), p.y(), p.z());
        };
        float t, u, v;
        expected = s::woop_intersect(ray, org, P(0), P(1), P(2), t_min, t_max, t, u, v);
      }
      ASSERT_EQ(AnyHit(bvh, o, d, t_min, t_max), expected) << "ray " << r;
      // consistent with the closest hit over the same segment
      ASSERT_EQ(Intersect(bvh, o, d, t_min, t_max).has_value(), expected) << "ray " << r;
      ++(expected ? hits : misses);
    }
    EXPECT_GT(hits, 300);
    EXPECT_GT(misses, 300);
  }
}

// A higher traversal cost makes the SAH stop earlier: fewer nodes, the same closest hits.
TEST(Bvh, TraversalCostTradesNodesForLeaves) {
  const Mesh m = RandomSoup(3000, 9);
  const Bvh a = BuildBvh(m, {.max_leaf_size = 8});
  const Bvh b = BuildBvh(m, {.max_leaf_size = 8, .traversal_cost = 4.f});
  EXPECT_LT(b.nodes.size() * 3, a.nodes.size() * 2);
  std::mt19937_64 rng(19);
  std::normal_distribution<float> g;
  int hits = 0;
  for (int r = 0; r < 1000; ++r) {
    const Eigen::Vector3f o(g(rng) * 3, g(rng) * 3, g(rng) * 3);
    const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    const auto x = Intersect(b, o, d);
    const auto y = BruteForce(m, o, d);
    ASSERT_EQ(x.has_value(), y.has_value()) << "ray " << r;
    if (!x) continue;
    ++hits;
    EXPECT_EQ(x->t, y->t) << "ray " << r;
    EXPECT_EQ(x->triangle, y->triangle) << "ray " << r;
  }
  EXPECT_GT(hits, 300);
  EXPECT_THROW(BuildBvh(m, {.traversal_cost = 0.f}), std::invalid_argument);
  EXPECT_THROW(BuildBvh(m, {.traversal_cost = NAN}), std::invalid_argument);
}

TEST(Bvh, SingleTriangleIsARootLeaf) {
  Mesh m;
  m.positions = {{0, 0, 5}, {1, 0, 5}, {0, 1, 5}};
  m.triangles = {{0, 1, 2}};
  const Bvh bvh = BuildBvh(m);
  ASSERT_EQ(bvh.nodes.size(), 1u);
  const auto h = Intersect(bvh, {0.25f, 0.25f, 0}, {0, 0, 1});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 5.f);
  EXPECT_FLOAT_EQ(h->u, 0.25f);
  EXPECT_FLOAT_EQ(h->v, 0.25f);
  EXPECT_FALSE(Intersect(bvh, {0.75f, 0.75f, 0}, {0, 0, 1}));  // beyond the hypotenuse
  EXPECT_FALSE(Intersect(bvh, {0.25f, 0.25f, 0}, {0, 0, -1}));
  EXPECT_FALSE(Intersect(bvh, {0.25f, 0.25f, 0}, {0, 0, 1}, 0.f, 4.9f));  // t_max
}

// Rays through vertices and edges of a closed mesh never escape (watertight test).
TEST(Bvh, ClosedMeshHasNoLeaks) {
  const Mesh m = MakeUvSphere({0.1f, -0.2f, 0.3f}, 3.f, 24, 48);
  const Bvh bvh = BuildBvh(m);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  int rays = 0;
  for (int o = 0; o < 20; ++o) {
    const Eigen::Vector3f org(u(rng), u(rng), u(rng));
    for (size_t v = 0; v < m.positions.size(); v += 3) {
      for (size_t w : {v, (v + 1) % m.positions.size()}) {
        // At a vertex, and at the midpoint of the edge between two vertices.
        const Eigen::Vector3f target = w == v ? m.positions[v] : 0.5f * (m.positions[v] + m.positions[w]);
        const Eigen::Vector3f d = (target - org).normalized();
        ASSERT_TRUE(Intersect(bvh, org, d)) << "origin " << org.transpose() << " vertex " << v;
        ++rays;
      }
    }
  }
  EXPECT_GT(rays, 10000);
}

TEST(Bvh, SameArraysForAnyThreadCount) {
  const Mesh m = MakeUvSphere({0, 0, 0}, 1, 150, 200);  // ~60k triangles: subtrees go parallel
  const Bvh a = BuildBvh(m, {.threads = 1});
  const Bvh b = BuildBvh(m, {.threads = 2});
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  EXPECT_EQ(std::memcmp(a.nodes.data(), b.nodes.data(), a.node_bytes()), 0);
  EXPECT_EQ(std::memcmp(a.triangles.data(), b.triangles.data(), a.triangle_bytes()), 0);
}

TEST(Bvh, IdenticalTrianglesStayWithinTheStack) {
  Mesh m;
  m.positions = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  for (int i = 0; i < 5000; ++i) m.triangles.push_back({0, 1, 2});
  const Bvh bvh = BuildBvh(m, {.max_leaf_size = 1});
  EXPECT_LE(bvh.depth, BVH_MAX_DEPTH);
  const auto h = Intersect(bvh, {0.2f, 0.2f, 0}, {0, 0, 1});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 1.f);
}

// The kernel's stack entries name a node's inner children by the first one's index and 2-bit
// offsets (bvh_layout.h): they must be consecutive nodes, in slot order.
TEST(Bvh, InnerChildrenAreConsecutiveNodes) {
  for (int leaf : {1, 4}) {
    const Bvh bvh = BuildBvh(RandomSoup(3000, 7), {.max_leaf_size = leaf});
    int checked = 0;
    for (const shared::BvhNode& n : bvh.nodes) {
      uint32_t next = 0;
      bool first = true;
      for (int c = 0; c < BVH_WIDTH; ++c) {
        if (((n.kinds >> (8 * c)) & 0xffu) != 0) continue;  // a leaf or an empty slot
        if (!first) {
          EXPECT_EQ(n.child[c], next);
        }
        ASSERT_LT(n.child[c], bvh.nodes.size());
        next = n.child[c] + 1, first = false, ++checked;
      }
    }
    EXPECT_EQ(checked + 1, int(bvh.nodes.size())) << "every node but the root is some node's inner child";
  }
  EXPECT_NO_THROW(CheckKernelNodeCount(BVH_MAX_NODES));
  EXPECT_THROW(CheckKernelNodeCount(uint64_t(BVH_MAX_NODES) + 1), std::runtime_error);
}

TEST(Bvh, PlanChunks) {
  // 64-byte nodes, 1 MiB bindings: 2^14 per chunk.
  ChunkPlan p = PlanChunks(100, 64, 1 << 20, "nodes");
  EXPECT_EQ(p.chunks, 1u);
  EXPECT_EQ(p.elements_per_chunk(), 16384u);
  p = PlanChunks(16384 * 3 + 1, 64, 1 << 20, "nodes");
  EXPECT_EQ(p.chunks, 4u);
  // 48-byte triangles: the largest power of two that fits, 2^14 * 48 = 768 KiB <= 1 MiB.
  p = PlanChunks(40000, 48, 1 << 20, "triangles");
  EXPECT_EQ(p.shift, 14u);
  EXPECT_EQ(p.chunks, 3u);
  EXPECT_LE(p.elements_per_chunk() * 48, uint64_t(1) << 20);
  EXPECT_THROW(PlanChunks(16384 * 8 + 1, 64, 1 << 20, "nodes"), std::runtime_error);
  EXPECT_THROW(PlanChunks(1, 64, 32, "nodes"), std::runtime_error);
}

}  // namespace
}  // namespace vircam
