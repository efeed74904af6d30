// The GPU ray caster against analytic scenes and against the CPU reference traversal.
#include "engine/ops/raycast.h"

#include <gtest/gtest.h>
#include "engine/gpu/context.h"
#include "engine/gpu/buffer.h"
#include <cstdlib>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>

#include "engine/core/camera_test_instances.h"
#include "engine/core/rotation.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

using testing::GpuTest;

// One small camera of every model.
std::vector<Camera> TinyCameras() {
  return {
      Camera(96, 48, EquirectModel{}),
      Camera(64, 48, PinholeModel{50, 50, 32, 24}),
      Camera(64, 64, DoubleSphereModel{16, 16, 32, 32, -0.18, 0.59}, 195.0),
      Camera(64, 64, KannalaBrandtModel{16, 16, 32, 32, {0.02, -0.005, 0.001, -0.0001}}),
      Camera(64, 64, UnifiedModel{24, 24, 32, 32, 0.6}),
      Camera(64, 64, ExtUnifiedModel{24, 24, 32, 32, 0.62, 1.1}),
      Camera(64, 48, RadTanModel{50, 50, 32, 24, -0.28, 0.07, 1e-4, -2e-4, 0}),
      Camera(64, 64, FovModel{18, 18, 32, 32, 0.9}),
      Camera(96, 16, CubeModel{}),  // six 16 x 16 faces side by side (cube:16)
      Camera(42, 21, EquirectModel{}),  // not a whole number of tiles or of 4 x 2 packets
  };
}

// The GPU-CPU agreement tests below run over every model of the registry.
TEST(RaycastCameras, CoverEveryModel) {
  for (std::string_view missing : testing::ModelsMissingFrom(TinyCameras())) ADD_FAILURE() << "no " << missing << " camera";
}

Eigen::Isometry3d CamFromWorld(const Mat3& world_from_cam_rotation, const Eigen::Vector3d& center) {
  Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
  w.linear() = world_from_cam_rotation;
  w.translation() = center;
  return w.inverse();
}

// GPU and CPU agree: the same hit or miss everywhere, depth to 1e-5 relative, the same triangle
// (where the depth is not a tie between two triangles), barycentrics and normals to 1e-4.
void ExpectSameAsCpu(const RaycastResult& gpu, const RaycastResult& cpu, const std::string& what) {
  ASSERT_EQ(gpu.depth.width, cpu.depth.width);
  int mismatched_hits = 0, far_depth = 0, other_triangle = 0;
  for (int y = 0; y < gpu.depth.height; ++y)
    for (int x = 0; x < gpu.depth.width; ++x) {
      const size_t i = size_t(y) * gpu.depth.width + x;
      if (gpu.mask.ptr<uint8_t>()[i] != cpu.mask.ptr<uint8_t>()[i]) {
        ++mismatched_hits;
        continue;
      }
      const float a = gpu.depth.at<float>(x, y, 0), b = cpu.depth.at<float>(x, y, 0);
      if (std::abs(a - b) > 1e-5f * std::abs(b)) ++far_depth;
      if (gpu.triangle[i] != cpu.triangle[i] && a != b) ++other_triangle;
      if (!gpu.normals.empty() && gpu.triangle[i] == cpu.triangle[i]) {
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(gpu.normals.at<float>(x, y, k), cpu.normals.at<float>(x, y, k), 1e-4f);
      }
      if (!gpu.barycentrics.empty() && gpu.triangle[i] == cpu.triangle[i]) {
        for (int k = 0; k < 2; ++k)
          EXPECT_NEAR(gpu.barycentrics.at<float>(x, y, k), cpu.barycentrics.at<float>(x, y, k), 1e-4f);
      }
    }
  EXPECT_EQ(mismatched_hits, 0) << what;
  EXPECT_EQ(far_depth, 0) << what;
  EXPECT_EQ(other_triangle, 0) << what;
}

// One Raycaster for the suite, so each pipeline (model x options) is compiled once; destroyed
// with the suite, before the shared context.
class Raycast : public GpuTest {
 protected:
  static void TearDownTestSuite() { shared_.reset(); }
  Raycaster& rc() {
    if (!shared_) shared_ = std::make_unique<Raycaster>(ctx());
    return *shared_;
  }
  static inline std::unique_ptr<Raycaster> shared_;
};

// A few cameras for the slower cases: equirect, pinhole, a fisheye beyond 180 degrees.
std::vector<Camera> FewCameras() {
  const auto all = TinyCameras();
  return {all[0], all[1], all[2]};
}

// Inside a tessellated sphere, from its centre: range = r, less at most the tessellation's
// computed error, for every camera model; and the GPU equals the CPU reference.
TEST_F(Raycast, InsideASphereRangeIsTheRadius) {
  const float r = 2.5f;
  const int rings = 48, segments = 96;
  const Eigen::Vector3f center(0.3f, -0.2f, 1.0f);
  const Bvh bvh = BuildBvh(MakeUvSphere(center, r, rings, segments));
  const double err = UvSphereMaxRelativeError(rings, segments);
  const Raycaster::Scene scene = rc().Upload(bvh);
  std::vector<RaycastJob> jobs;
  for (const Camera& cam : TinyCameras())
    jobs.push_back({cam, CamFromWorld(RotationFromYawPitchRoll(25, -10, 5), center.cast<double>())});
  const auto results = rc().Run(scene, jobs);
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Camera& cam = jobs[j].camera;
    int valid = 0;
    for (int y = 0; y < cam.height(); ++y)
      for (int x = 0; x < cam.width(); ++x) {
        const bool sees = cam.unproject({x + 0.5, y + 0.5}).has_value();
        const float d = results[j].depth.at<float>(x, y, 0);
        if (!sees) continue;
        ++valid;
        ASSERT_EQ(results[j].mask.at<uint8_t>(x, y, 0), 255) << cam << " pixel " << x << "," << y;
        EXPECT_GE(d, r * (1 - err) - 1e-5 * r) << cam;
        EXPECT_LE(d, r * (1 + 1e-6)) << cam;
      }
    EXPECT_GT(valid, cam.width() * cam.height() / 2) << cam;
    ExpectSameAsCpu(results[j], RaycastCpu(bvh, jobs[j]), cam.Describe());
  }
}

// Inside an axis-aligned box room: range and z-depth are plane distances, computed in double.
TEST_F(Raycast, BoxRoomDepthIsThePlaneDistance) {
  const Eigen::Vector3d lo(-2, -1, -4), hi(3, 1.5, 2);
  const Bvh bvh = BuildBvh(MakeBox(lo.cast<float>(), hi.cast<float>(), 4));
  const auto scene = rc().Upload(bvh);
  const Eigen::Vector3d c(0.4, -0.3, 0.7);
  const Mat3 world_from_cam = RotationFromYawPitchRoll(-40, 15, 10);
  for (DepthKind kind : {DepthKind::Range, DepthKind::Z}) {
    std::vector<RaycastJob> jobs;
    for (const Camera& cam : kind == DepthKind::Range ? TinyCameras() : FewCameras())
      jobs.push_back({cam, CamFromWorld(world_from_cam, c)});
    const auto results = rc().Run(scene, jobs, {.kind = kind});
    for (size_t j = 0; j < jobs.size(); ++j) {
      const Camera& cam = jobs[j].camera;
      for (int y = 0; y < cam.height(); ++y)
        for (int x = 0; x < cam.width(); ++x) {
          const auto ray = cam.unproject({x + 0.5, y + 0.5});
          if (!ray) continue;
          const Eigen::Vector3d d = world_from_cam * *ray;
          double t = INFINITY;
          for (int k = 0; k < 3; ++k) {
            if (d[k] > 0) t = std::min(t, (hi[k] - c[k]) / d[k]);
            if (d[k] < 0) t = std::min(t, (lo[k] - c[k]) / d[k]);
          }
          const double want = kind == DepthKind::Z ? t * ray->z() : t;
          EXPECT_NEAR(results[j].depth.at<float>(x, y, 0), want, 2e-5 * t) << cam << " " << x << "," << y;
        }
    }
  }
}

// One triangle seen by a pinhole from known poses: the hit mask equals the analytic inside test
// (double precision) at every pixel whose ray is not within 1e-6 of an edge.
TEST_F(Raycast, SingleTriangleMaskEdges) {
  Mesh m;
  m.positions = {{-1.f, -0.7f, 4.f}, {1.3f, -0.5f, 5.f}, {0.1f, 1.1f, 3.5f}};
  m.triangles = {{0, 1, 2}};
  const Bvh bvh = BuildBvh(m);
  const auto scene = rc().Upload(bvh);
  const Camera cam(80, 60, PinholeModel{45, 45, 40, 30});
  std::vector<RaycastJob> jobs;
  for (int i = 0; i < 3; ++i)
    jobs.push_back({cam, CamFromWorld(RotationFromYawPitchRoll(5.0 * i, -3.0 * i, 7.0 * i), {0.2 * i, -0.1 * i, 0})});
  const auto results = rc().Run(scene, jobs, {.want_barycentrics = true, .want_normals = true});
  const Eigen::Vector3d a = m.positions[0].cast<double>(), b = m.positions[1].cast<double>(),
                        c = m.positions[2].cast<double>();
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Eigen::Isometry3d world_from_cam = jobs[j].cam_from_world.inverse();
    int hits = 0, checked = 0;
    for (int y = 0; y < cam.height(); ++y)
      for (int x = 0; x < cam.width(); ++x) {
        const Eigen::Vector3d d = world_from_cam.linear() * *cam.unproject({x + 0.5, y + 0.5});
        const Eigen::Vector3d o = world_from_cam.translation();
        // Moeller-Trumbore in double.
        const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
        const double det = e1.dot(p);
        const Eigen::Vector3d s = o - a, q = s.cross(e1);
        const double u = s.dot(p) / det, v = d.dot(q) / det, t = e2.dot(q) / det;
        if (std::min({u, v, 1 - u - v}) > -1e-6 && std::min({u, v, 1 - u - v}) < 1e-6) continue;
        ++checked;
        const bool inside = u > 0 && v > 0 && u + v < 1 && t > 0;
        hits += inside;
        ASSERT_EQ(results[j].mask.at<uint8_t>(x, y, 0) == 255, inside) << "pose " << j << " pixel " << x << "," << y;
        if (inside) {
          EXPECT_NEAR(results[j].depth.at<float>(x, y, 0), t, 1e-5 * t);
          EXPECT_NEAR(results[j].barycentrics.at<float>(x, y, 0), u, 1e-4);
          EXPECT_NEAR(results[j].barycentrics.at<float>(x, y, 1), v, 1e-4);
          EXPECT_EQ(results[j].triangle[size_t(y) * cam.width() + x], 0u);
        }
      }
    EXPECT_GT(hits, 200) << "pose " << j;
    EXPECT_GT(checked, cam.width() * cam.height() * 9 / 10);
    ExpectSameAsCpu(results[j], RaycastCpu(bvh, jobs[j], {.want_barycentrics = true, .want_normals = true}),
                    "pose " + std::to_string(j));
  }
}

// A closed mesh: no ray escapes from random interior poses (many poses in one submission).
TEST_F(Raycast, ClosedMeshNoRayEscapes) {
  Mesh m = MakeBox({-3, -2, -3}, {3, 2, 3}, 6);
  m.Append(MakeUvSphere({0.5f, 0.5f, 0.5f}, 0.8f, 12, 24));  // an obstacle inside the room
  const Bvh bvh = BuildBvh(m);
  const auto scene = rc().Upload(bvh);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5), ang(-180, 180);
  std::vector<RaycastJob> jobs;
  for (int i = 0; i < 12; ++i) {
    Eigen::Vector3d c(u(rng) * 1.8, u(rng), u(rng) * 1.8);
    if ((c - Eigen::Vector3d(0.5, 0.5, 0.5)).norm() < 0.9) c.x() += 2.0;  // not inside the obstacle
    jobs.push_back({Camera(64, 32, EquirectModel{}), CamFromWorld(RotationFromYawPitchRoll(ang(rng), ang(rng) / 2, ang(rng)), c)});
  }
  const auto results = rc().Run(scene, jobs);
  for (size_t j = 0; j < jobs.size(); ++j) {
    int misses = 0;
    for (uint8_t v : std::span(results[j].mask.ptr<uint8_t>(), 64 * 32)) misses += v != 255;
    EXPECT_EQ(misses, 0) << "pose " << j;
  }
  ExpectSameAsCpu(results[5], RaycastCpu(bvh, jobs[5]), "pose 5");
}

// GPU vs CPU on a random triangle soup (many misses, overlaps, all outputs), and the same result
// when the arrays are split across several bindings by an artificially small limit.
TEST_F(Raycast, SplitAcrossBindingsGivesTheSameResult) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> c(-4, 4), e(-0.6f, 0.6f);
  Mesh m;
  for (uint32_t i = 0; i < 900; ++i) {
    Eigen::Vector3f base(c(rng), c(rng), c(rng) + 6);
    for (int k = 0; k < 3; ++k) m.positions.push_back(base + Eigen::Vector3f(e(rng), e(rng), e(rng)));
    m.triangles.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  const Bvh bvh = BuildBvh(m);
  const auto whole = rc().Upload(bvh);
  const auto split = rc().Upload(bvh, {.max_binding_bytes = 8192});
  EXPECT_EQ(whole.triangle_chunks(), 1u);
  EXPECT_GT(split.triangle_chunks(), 4u);
  EXPECT_GT(split.node_chunks(), 1u);
  const RaycastOptions opt{.want_barycentrics = true, .want_normals = true};
  std::vector<RaycastJob> jobs;
  for (const Camera& cam : FewCameras()) jobs.push_back({cam, CamFromWorld(Mat3::Identity(), {0, 0, 0})});
  const auto a = rc().Run(whole, jobs, opt);
  const auto b = rc().Run(split, jobs, opt);
  for (size_t j = 0; j < jobs.size(); ++j) {
    EXPECT_EQ(a[j].depth.data, b[j].depth.data) << jobs[j].camera;
    EXPECT_EQ(a[j].triangle, b[j].triangle);
    EXPECT_EQ(a[j].normals.data, b[j].normals.data);
    ExpectSameAsCpu(a[j], RaycastCpu(bvh, jobs[j], opt), jobs[j].camera.Describe());
  }
}


// RaycastJob::into: the outputs land in the caller's memory (here one batch array per output, at
// an odd offset, so nothing may assume alignment) with the very bytes of the result's own arrays,
// which are then left empty; a span of the wrong size is refused before anything runs.
TEST_F(Raycast, IntoCallerMemoryEqualsTheResultArrays) {
  const Bvh bvh = BuildBvh(MakeBox({-2, -1, -3}, {3, 1.5f, 2}, 2));
  const auto scene = rc().Upload(bvh);
  const Camera cam = Camera::Equirect(32, 16);
  const size_t px = 32 * 16;
  const RaycastOptions o{.want_barycentrics = true, .want_normals = true};
  std::vector<RaycastJob> jobs = {{cam, CamFromWorld(RotationFromYawPitchRoll(30, 5, 0), {0.5, 0.2, -0.4})},
                                  {cam, CamFromWorld(RotationFromYawPitchRoll(-70, 20, 5), {-1, 0, 1})}};
  const auto own = rc().Run(scene, jobs, o);
  std::vector<std::byte> depth(1 + 2 * px * 4), mask(1 + 2 * px), tri(1 + 2 * px * 4), bary(1 + 2 * px * 8),
      normal(1 + 2 * px * 12);
  for (size_t j = 0; j < 2; ++j)
    jobs[j].into = {std::span(depth).subspan(1 + j * px * 4, px * 4), std::span(mask).subspan(1 + j * px, px),
                    std::span(tri).subspan(1 + j * px * 4, px * 4), std::span(bary).subspan(1 + j * px * 8, px * 8),
                    std::span(normal).subspan(1 + j * px * 12, px * 12)};
  const auto into = rc().Run(scene, jobs, o);
  for (size_t j = 0; j < 2; ++j) {
    EXPECT_TRUE(into[j].depth.data.empty() && into[j].mask.data.empty() && into[j].triangle.empty() &&
                into[j].barycentrics.data.empty() && into[j].normals.data.empty());
    EXPECT_EQ(0, std::memcmp(depth.data() + 1 + j * px * 4, own[j].depth.data.data(), px * 4));
    EXPECT_EQ(0, std::memcmp(mask.data() + 1 + j * px, own[j].mask.data.data(), px));
    EXPECT_EQ(0, std::memcmp(tri.data() + 1 + j * px * 4, own[j].triangle.data(), px * 4));
    EXPECT_EQ(0, std::memcmp(bary.data() + 1 + j * px * 8, own[j].barycentrics.data.data(), px * 8));
    EXPECT_EQ(0, std::memcmp(normal.data() + 1 + j * px * 12, own[j].normals.data.data(), px * 12));
  }
  EXPECT_EQ(std::count(own[0].mask.data.begin(), own[0].mask.data.end(), std::byte{255}), long(px));  // a closed room
  jobs[1].into.depth = jobs[1].into.depth.first(px * 4 - 4);
  EXPECT_THROW(rc().Run(scene, jobs, o), std::invalid_argument);
  for (RaycastJob& j : jobs) j.into = {};
  jobs[1].into.normals = std::span(normal).subspan(1, px * 12);
  EXPECT_THROW(rc().Run(scene, jobs, {}), std::invalid_argument);  // normals not asked for
}

// The same at 16-byte offsets of page-aligned memory, where the device can import it
// (VK_EXT_external_memory_host): the kernel writes the caller's bytes itself, the same bytes, and
// nothing around them; no imported buffer outlives the call.
TEST_F(Raycast, IntoImportedCallerMemoryIsWrittenInPlace) {
  if (ctx().host_import_alignment() == 0) GTEST_SKIP() << ctx().info().name << " cannot import host memory";
  const Bvh bvh = BuildBvh(MakeBox({-2, -1, -3}, {3, 1.5f, 2}, 2));
  const auto scene = rc().Upload(bvh);
  const Camera cam = Camera::Equirect(36, 18);
  const size_t px = 36 * 18, page = 4096;
  const RaycastOptions o{.want_barycentrics = true, .want_normals = true};
  std::vector<RaycastJob> jobs = {{cam, CamFromWorld(RotationFromYawPitchRoll(30, 5, 0), {0.5, 0.2, -0.4})},
                                  {cam, CamFromWorld(RotationFromYawPitchRoll(-70, 20, 5), {-1, 0, 1})}};
  const auto own = rc().Run(scene, jobs, o);
  const size_t bytes = 16 * page;
  std::unique_ptr<std::byte, decltype(&std::free)> block(static_cast<std::byte*>(std::aligned_alloc(page, bytes)), &std::free);
  std::memset(block.get(), 0xCD, bytes);
  size_t at = 32;
  auto take = [&](size_t n) {
    const std::span<std::byte> s(block.get() + at, n);
    at += (n + 16 + 15) / 16 * 16;  // 16 bytes or more left untouched between the outputs
    return s;
  };
  std::vector<std::byte> mask(2 * px);
  for (size_t j = 0; j < 2; ++j)
    jobs[j].into = {take(px * 4), std::span(mask).subspan(j * px, px), take(px * 4), take(px * 8), take(px * 12)};
  ASSERT_LE(at, bytes);
  const size_t made = gpu::HostImportsMade();
  const auto into = rc().Run(scene, jobs, o);
  EXPECT_EQ(gpu::HostImportsMade() - made, 8u);  // depth, triangle, barycentrics, normals of 2 jobs
  EXPECT_EQ(gpu::LiveHostImports(), 0u);
  for (size_t j = 0; j < 2; ++j) {
    const RaycastInto& in = jobs[j].into;
    EXPECT_EQ(0, std::memcmp(in.depth.data(), own[j].depth.data.data(), px * 4));
    EXPECT_EQ(0, std::memcmp(in.triangle.data(), own[j].triangle.data(), px * 4));
    EXPECT_EQ(0, std::memcmp(in.barycentrics.data(), own[j].barycentrics.data.data(), px * 8));
    EXPECT_EQ(0, std::memcmp(in.normals.data(), own[j].normals.data.data(), px * 12));
    EXPECT_EQ(0, std::memcmp(in.mask.data(), own[j].mask.data.data(), px));
  }
  // Everything but the outputs is still 0xCD.
  size_t touched = 0;
  for (size_t i = 0; i < bytes; ++i) {
    bool inside = false;
    for (const RaycastJob& j : jobs)
      for (std::span<std::byte> s : {j.into.depth, j.into.triangle, j.into.barycentrics, j.into.normals})
        inside = inside || (block.get() + i >= s.data() && block.get() + i < s.data() + s.size());
    if (!inside) touched += block.get()[i] != std::byte{0xCD};
  }
  EXPECT_EQ(touched, 0u);
}

}  // namespace
}  // namespace vircam
