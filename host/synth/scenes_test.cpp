// The procedural scenes: consistent, deterministic, sized like the paper's, with feature-rich
// textures, and walkable routes that the geometry itself (checked with the CPU BVH, independently
// of the declared obstacles) leaves clear.
#include "host/synth/scenes.h"

#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "engine/core/bvh.h"
#include "engine/ops/raycast.h"
#include "engine/ops/render.h"
#include "host/localize/features.h"
#include "host/synth/synth.h"
#include "host/synth/textures.h"

namespace vircam::synth {
namespace {

class SynthScenes : public ::testing::TestWithParam<std::string> {};

// One scene per name for the tests that only read it (making one takes most of a second).
const SynthScene& Cached(const std::string& name) {
  static std::map<std::string, SynthScene> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, MakeSynthScene(name, 7)).first;
  return it->second;
}

TEST_P(SynthScenes, ConsistentAndSizedLikeThePapers) {
  const SynthScene& s = Cached(GetParam());
  EXPECT_EQ(s.name, GetParam());
  Mesh mesh = s.scene.mesh;
  const MeshStats stats = ValidateMesh(mesh, s.name);
  EXPECT_EQ(stats.degenerate_removed, 0u);
  ASSERT_EQ(s.scene.triangle_material.size(), s.scene.mesh.triangle_count());
  EXPECT_EQ(s.scene.mesh.uvs.size(), s.scene.mesh.vertex_count());
  EXPECT_EQ(s.scene.mesh.normals.size(), s.scene.mesh.vertex_count());
  for (uint32_t m : s.scene.triangle_material) ASSERT_LT(m, s.scene.materials.size());
  for (const Material& m : s.scene.materials)
    if (m.base_color_texture >= 0) {
      ASSERT_LT(size_t(m.base_color_texture), s.scene.textures.size());
    }
  // Tens of metres across, floor at 0.
  const Eigen::Vector3f extent = stats.bounds_max - stats.bounds_min;
  EXPECT_GE(std::max(extent.x(), extent.z()), 35.f);
  EXPECT_LE(std::max(extent.x(), extent.z()), 120.f);
  EXPECT_NEAR(stats.bounds_min.y(), 0.f, 1e-6f);
  // Day: one sun; night: one point light per lamp, each just below its lamp.
  ASSERT_EQ(s.scene.lights.size(), 1u);
  EXPECT_EQ(s.scene.lights[0].kind, Light::Kind::Directional);
  EXPECT_LT(s.scene.lights[0].direction.y(), -0.5f);  // the sun shines down
  ASSERT_GE(s.night_lights.size(), 8u);
  ASSERT_EQ(s.night_lights.size(), s.lamp_positions.size());
  for (size_t i = 0; i < s.night_lights.size(); ++i) {
    EXPECT_EQ(s.night_lights[i].kind, Light::Kind::Point);
    EXPECT_LT((s.night_lights[i].position - s.lamp_positions[i]).norm(), 0.5f);
  }
  EXPECT_LT(s.night_ambient.maxCoeff(), 0.2f * s.day_ambient.minCoeff());
}

TEST_P(SynthScenes, RouteIsWalkableAndClearOfGeometry) {
  const SynthScene& s = Cached(GetParam());
  const Bvh bvh = BuildBvh(s.scene.mesh);
  ASSERT_GE(s.route.size(), s.route_open ? 2u : 3u);
  // Sample the route (closed unless route_open) every 0.5 m; also 0.8 m to each side, and as far
  // as the query trajectories go if that is farther.
  const float q = std::max(0.8f, s.query_offset + 0.15f);
  for (size_t i = 0; i + (s.route_open ? 1 : 0) < s.route.size(); ++i) {
    const Vec2f a = s.route[i], b = s.route[(i + 1) % s.route.size()];
    const Vec2f side = Vec2f(-(b - a).y(), (b - a).x()).normalized();
    const int steps = int(std::ceil((b - a).norm() / 0.5f));
    for (int k = 0; k < steps; ++k)
      for (float off : {-q, -0.8f, 0.f, 0.8f, q}) {
        const Vec2f p = a + (b - a) * (float(k) / float(steps)) + side * off;
        ASSERT_TRUE(s.walkable.Contains(p, 0.4f)) << s.name << " at " << p.transpose();
        // Independently: horizontal rays at eye height and at knee height meet no geometry within 0.4 m.
        for (float y : {0.3f, s.eye_height})
          for (int d = 0; d < 16; ++d) {
            const float az = float(2 * M_PI) * float(d) / 16.f;
            const auto hit = Intersect(bvh, Eigen::Vector3f(p.x(), y, p.y()), Eigen::Vector3f(std::sin(az), 0, std::cos(az)));
            if (hit) {
              ASSERT_GT(hit->t, 0.4f) << s.name << " at " << p.transpose() << " y " << y;
            }
          }
        // And the floor is below, at 0.
        const auto down = Intersect(bvh, Eigen::Vector3f(p.x(), s.eye_height, p.y()), Eigen::Vector3f(0, -1, 0));
        ASSERT_TRUE(down);
        EXPECT_NEAR(down->t, s.eye_height, 1e-4f);
      }
  }
  // Obstacles are not walkable: the centre of every blocked disc and rect.
  for (const auto& d : s.walkable.blocked_discs) EXPECT_FALSE(s.walkable.Contains(d.center, 0.f));
  for (const auto& r : s.walkable.blocked_rects) EXPECT_FALSE(s.walkable.Contains((r.lo + r.hi) / 2, 0.f));
}

TEST_P(SynthScenes, DeterministicFromTheSeed) {
  const SynthScene& a = Cached(GetParam());
  const SynthScene b = MakeSynthScene(GetParam(), 7), c = MakeSynthScene(GetParam(), 8);
  ASSERT_EQ(a.scene.textures.size(), b.scene.textures.size());
  ASSERT_EQ(a.scene.mesh.positions.size(), b.scene.mesh.positions.size());
  EXPECT_TRUE(a.scene.mesh.positions == b.scene.mesh.positions);
  size_t differ = 0;
  for (size_t i = 0; i < a.scene.textures.size(); ++i) {
    EXPECT_EQ(a.scene.textures[i].image.data, b.scene.textures[i].image.data) << a.scene.textures[i].name;
    differ += a.scene.textures[i].image.data != c.scene.textures[i].image.data;
  }
  EXPECT_EQ(differ, a.scene.textures.size());  // another seed changes every texture
}

// Every texture gives SIFT something to find (no empty surface), and signs and posters differ.
TEST_P(SynthScenes, EveryTextureIsFeatureRich) {
  const SynthScene& s = Cached(GetParam());
  FeatureOptions fo;
  fo.max_width = 256;  // at half size, so it takes structure at a larger scale too
  for (const Texture& t : s.scene.textures) {
    const size_t n = ExtractFeatures(t.image, fo).size();
    EXPECT_GE(n, 20u) << s.name << " " << t.name;
  }
  for (size_t i = 0; i + 1 < s.scene.textures.size(); ++i)
    for (size_t j = i + 1; j < s.scene.textures.size(); ++j)
      if (s.scene.textures[i].image.width == s.scene.textures[j].image.width) {
        EXPECT_NE(s.scene.textures[i].image.data, s.scene.textures[j].image.data)
            << s.scene.textures[i].name << " " << s.scene.textures[j].name;
      }
}

INSTANTIATE_TEST_SUITE_P(All, SynthScenes, ::testing::Values("atrium", "concourse", "hall", "hall-periodic"));

// hall-periodic is exactly periodic where it means to be: seen from two places a whole period
// (5 m) apart, along x or across (z), every pixel that shows floor or ceiling in both views has
// the same colour (rendered with RenderCpu; the day light is the ambient alone, the sun being shut
// out, so a surface's colour is its texture's). The same check on the hall, whose floor is laid
// cell by cell, finds different colours.
double SameColourShare(const SynthScene& s, const Eigen::Vector3d& a, const Eigen::Vector3d& b, size_t* compared) {
  const Bvh bvh = BuildBvh(s.scene.mesh);
  const Camera cam = Camera::Equirect(160, 80);
  RenderOptions day = DayRenderOptions(s);
  day.want_depth = false;
  Image rgb[2];
  std::vector<uint32_t> tri[2];
  int k = 0;
  for (const Eigen::Vector3d& c : {a, b}) {
    // Upright, looking along +x (the route's heading); image y is world -y.
    Eigen::Matrix3d r_wc;
    r_wc << 0, 0, 1, 0, -1, 0, 1, 0, 0;
    const Pose p = Pose::FromWorldFromCam(Eigen::Quaterniond(r_wc), c);
    rgb[k] = RenderCpu(s.scene, bvh, RenderJob{cam, p.cam_from_world()}, day).rgb;
    tri[k] = RaycastCpu(bvh, RaycastJob{cam, p.cam_from_world()}).triangle;
    ++k;
  }
  auto surface = [&](uint32_t t) {
    if (t >= s.scene.triangle_material.size()) return false;
    const std::string& n = s.scene.materials[s.scene.triangle_material[t]].name;
    return n == "floor_tiles" || n == "ceiling";
  };
  size_t same = 0, n = 0;
  for (size_t i = 0; i < tri[0].size(); ++i) {
    if (!surface(tri[0][i]) || !surface(tri[1][i])) continue;
    ++n;
    int diff = 0;
    for (int c = 0; c < 3; ++c)
      diff = std::max(diff, std::abs(int(rgb[0].at<uint8_t>(int(i % 160), int(i / 160), c)) -
                                     int(rgb[1].at<uint8_t>(int(i % 160), int(i / 160), c))));
    same += diff <= 2;
  }
  *compared = n;
  return n ? double(same) / double(n) : 0;
}

TEST(SynthScenes, PeriodicHallLooksTheSameAPeriodAway) {
  const SynthScene& s = Cached("hall-periodic");
  size_t n = 0;
  const double along = SameColourShare(s, {-3.3, 1.6, 0}, {1.7, 1.6, 0}, &n);
  EXPECT_GT(n, 4000u);
  const double across = SameColourShare(s, {-3.3, 1.6, 0}, {-3.3, 1.6, 5}, &n);
  EXPECT_GT(n, 3000u);
  size_t n_hall = 0;
  const double hall = SameColourShare(Cached("hall"), {-3.3, 1.6, 0}, {1.7, 1.6, 0}, &n_hall);
  std::printf("[ synth    ] floor and ceiling pixels of the same colour 5 m apart: hall-periodic %.4f along, %.4f across; hall %.4f\n",
              along, across, hall);
  EXPECT_GE(along, 0.99);
  EXPECT_GE(across, 0.99);
  EXPECT_LT(hall, 0.5);
}

TEST(SynthScenes, UnknownNameListsTheNames) {
  try {
    MakeSynthScene("plaza", 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("atrium, concourse, hall"), std::string::npos);
  }
}

TEST(SynthRng, SplitMix64ReferenceValues) {
  // SplitMix64 from state 0 (Vigna's reference implementation's first outputs).
  Rng r(0);
  EXPECT_EQ(r.Next(), 0xe220a8397b1dcdafull);
  EXPECT_EQ(r.Next(), 0x6e789e6aa1b965f4ull);
  EXPECT_EQ(r.Next(), 0x06c45d188009454full);
  // Uniform in [0, 1) and Normal with about the right moments.
  Rng u(5);
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double x = u.Normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.03);
  EXPECT_NEAR(sum2 / n, 1.0, 0.04);
}

}  // namespace
}  // namespace vircam::synth
