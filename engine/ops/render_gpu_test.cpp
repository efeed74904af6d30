// Renderer (shaders/render.comp) against the CPU reference RenderCpu, and against the analytic
// facts RenderCpu's tests check (engine/ops/render_test.cpp): RGB and depth from the same rays.
#include <gtest/gtest.h>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"

#include <cmath>

#include "engine/core/rotation.h"
#include "engine/ops/raycast.h"
#include "engine/ops/render.h"
#include "engine/ops/render_test_util.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

using testing::AddQuad;
using testing::Flat;
using Eigen::Vector3f;

// A box room (floor textured with a fine checker + smooth colours, walls flat), a textured
// sphere standing in it (smooth normals), a sun through the ceiling's opening, a lamp, a spot
// light and an area light, so every shading path runs: textures at many mip levels, shadows,
// every kind of light, vertex normals.
Scene TestRoom() {
  Scene s;
  s.textures.push_back(testing::MakeTexture(64, 64, [](float u, float v) {
    const int i = int(u * 64), j = int(v * 64);
    const float c = ((i / 4 + j / 4) & 1) ? 0.9f : 0.1f;
    return Vector3f(c, 0.5f + 0.4f * std::sin(6.283f * u), 0.5f + 0.4f * std::cos(6.283f * v));
  }));
  s.textures.push_back(testing::MakeTexture(32, 16, [](float u, float v) {
    return Vector3f(0.5f + 0.4f * std::sin(6.283f * 3 * u), 0.3f + 0.3f * v, 0.6f);
  }));
  s.materials = {Flat({1, 1, 1}, 0), Flat({0.7f, 0.6f, 0.5f}), Flat({0.4f, 0.5f, 0.8f}), Flat({1, 1, 1}, 1)};
  s.materials[2].emissive = Vector3f(0.05f, 0.02f, 0.0f);
  // Floor y = 1.5 (y down), walls at x = +-4, z = +-4, ceiling y = -2.5; 8 x 8 cells each.
  AddQuad(s, {-4, 1.5f, -4}, {4, 1.5f, -4}, {4, 1.5f, 4}, {-4, 1.5f, 4}, 0, 6.f, 8);
  AddQuad(s, {-4, -2.5f, -4}, {-4, 1.5f, -4}, {-4, 1.5f, 4}, {-4, -2.5f, 4}, 1, 1.f, 4);
  AddQuad(s, {4, -2.5f, -4}, {4, -2.5f, 4}, {4, 1.5f, 4}, {4, 1.5f, -4}, 1, 1.f, 4);
  AddQuad(s, {-4, -2.5f, 4}, {-4, 1.5f, 4}, {4, 1.5f, 4}, {4, -2.5f, 4}, 2, 1.f, 4);
  AddQuad(s, {-4, -2.5f, -4}, {4, -2.5f, -4}, {4, 1.5f, -4}, {-4, 1.5f, -4}, 2, 1.f, 4);
  Mesh ball = testing::MakeTexturedSphere(0.8f, 12, 24);
  for (auto& p : ball.positions) p += Vector3f(1.f, 0.7f, 2.f);
  // Smooth normals: the sphere's radial directions; the rest of the mesh gets 0 (geometric normal).
  s.mesh.normals.assign(s.mesh.vertex_count(), Vector3f::Zero());
  ball.normals.clear();
  for (const auto& p : ball.positions) ball.normals.push_back((p - Vector3f(1.f, 0.7f, 2.f)).normalized());
  s.mesh.Append(ball);
  s.triangle_material.resize(s.mesh.triangle_count(), 3);
  Light sun;
  sun.direction = Vector3f(0.3f, 1.f, 0.2f).normalized();
  sun.intensity = 1.2f;
  Light lamp;
  lamp.kind = Light::Kind::Point;
  lamp.position = Vector3f(-2.f, -1.5f, 1.f);
  lamp.intensity = 4.f;
  lamp.range = 9.f;
  lamp.color = Vector3f(1.f, 0.8f, 0.6f);
  Light spot;  // onto the floor and the sphere, its cone edge across both
  spot.kind = Light::Kind::Spot;
  spot.position = Vector3f(2.5f, -2.f, -1.f);
  spot.direction = Vector3f(-0.4f, 1.f, 0.7f).normalized();
  spot.inner_cone = 0.3f;
  spot.outer_cone = 0.6f;
  spot.intensity = 8.f;
  spot.color = Vector3f(0.6f, 0.8f, 1.f);
  Light panel;  // a ceiling panel over the sphere: soft shadows
  panel.kind = Light::Kind::Area;
  panel.position = Vector3f(0.5f, -2.4f, 1.5f);
  panel.direction = Vector3f(0.f, 1.f, 0.f);
  panel.right = Vector3f(1.f, 0.f, 0.f);
  panel.width = 1.5f;
  panel.height = 1.f;
  panel.intensity = 2.f;
  panel.samples = 3;
  s.lights = {lamp, spot, panel};
  // The sun comes through: no ceiling over the room's middle is modelled, so it lights the floor.
  s.lights.push_back(sun);
  return s;
}

std::vector<RenderJob> TestJobs() {
  auto pose = [](double yaw, double pitch, double roll, const Eigen::Vector3d& c) {
    Eigen::Isometry3d cam_from_world(RotationFromYawPitchRoll(yaw, pitch, roll).transpose());
    cam_from_world.translation() = -(cam_from_world.linear() * c);
    return cam_from_world;
  };
  return {
      {Camera::Equirect(96, 48), pose(20, 0, 0, {-1.0, -0.3, -1.5})},
      {Camera(64, 48, PinholeModel{40, 40, 32, 24}), pose(25, -20, 3, {-2.0, -0.5, -3.0})},
      {Camera(64, 64, DoubleSphereModel{20, 20, 32, 32, -0.2, 0.6}, 195.0), pose(-10, -30, 0, {0.5, -1.0, -2.0})},
      {Camera(96, 16, CubeModel{}), pose(0, 0, 0, {-0.5, -0.2, 0.0})},
  };
}

class RenderGpu : public testing::GpuTest {};

TEST_F(RenderGpu, MatchesTheCpuReference) {
  const Scene scene = TestRoom();
  const Bvh bvh = BuildBvh(scene.mesh);
  Renderer renderer(ctx());
  const Renderer::SceneData data = renderer.Upload(scene, bvh);
  const std::vector<RenderJob> jobs = TestJobs();
  for (const bool shadows : {true, false}) {
    RenderOptions o;
    o.lighting.shadows = shadows;
    o.lighting.ambient = Vector3f(0.15f, 0.15f, 0.2f);
    o.lighting.exposure = 1.5f;
    o.background = Vector3f(0.2f, 0.4f, 0.6f);
    const std::vector<RenderResult> gpu = renderer.Run(data, jobs, o);
    ASSERT_EQ(gpu.size(), jobs.size());
    for (size_t j = 0; j < jobs.size(); ++j) {
      const RenderResult cpu = RenderCpu(scene, bvh, jobs[j], o);
      const double psnr = testing::Psnr(gpu[j].rgb, cpu.rgb);
      int max_diff = 0;
      size_t rgb_diff = 0, mask_diff = 0, depth_bad = 0;
      for (size_t i = 0; i < cpu.rgb.byte_size(); ++i) {
        const int d = std::abs(int(gpu[j].rgb.ptr<uint8_t>()[i]) - int(cpu.rgb.ptr<uint8_t>()[i]));
        max_diff = std::max(max_diff, d);
        rgb_diff += d != 0;
      }
      for (size_t i = 0; i < cpu.mask.byte_size(); ++i) {
        mask_diff += gpu[j].mask.ptr<uint8_t>()[i] != cpu.mask.ptr<uint8_t>()[i];
        const float a = gpu[j].depth.ptr<float>()[i], b = cpu.depth.ptr<float>()[i];
        depth_bad += std::abs(a - b) > 1e-5f * std::max(std::abs(b), 1.f);
      }
      RecordProperty("psnr_" + std::to_string(j) + (shadows ? "_shadows" : ""), std::to_string(psnr));
      std::printf("job %zu (%s, shadows %d): PSNR %.1f dB, max diff %d, differing channel values %zu of %zu, mask diffs %zu, depth diffs %zu\n",
                  j, std::string(jobs[j].camera.model_name()).c_str(), int(shadows), psnr, max_diff, rgb_diff,
                  cpu.rgb.byte_size(), mask_diff, depth_bad);
      // Same arrays, same float math: on a CPU driver (lavapipe, the CI driver) every byte is
      // equal, measured 0 differing channel values in each of the 8 jobs. A GPU's unorm
      // conversion, pow and log2 may differ in their last bits, which can move a trilinear weight
      // or an 8-bit rounding: there only the PSNR and a bound on single values are asserted (the
      // bound the test held before it was measured exact on lavapipe).
      EXPECT_GE(psnr, 45.0) << "job " << j;
      if (ctx().info().type == VK_PHYSICAL_DEVICE_TYPE_CPU) {
        EXPECT_EQ(max_diff, 0) << "job " << j;
        EXPECT_EQ(rgb_diff, 0u) << "job " << j;
      } else {
        EXPECT_LE(max_diff, 24) << "job " << j;
      }
      EXPECT_EQ(mask_diff, 0u) << "job " << j;
      EXPECT_EQ(depth_bad, 0u) << "job " << j;
    }
  }
}

TEST_F(RenderGpu, DepthIsTheRaycastersAndColourEdgesAreDepthEdges) {
  Scene s;
  s.materials = {Flat({1.f, 1.f, 1.f}), Flat({1.f, 0.f, 0.f})};
  AddQuad(s, {-10, -10, 6}, {10, -10, 6}, {10, 10, 6}, {-10, 10, 6}, 0);
  AddQuad(s, {-0.73f, -0.41f, 3}, {0.52f, -0.41f, 3}, {0.52f, 0.66f, 3}, {-0.73f, 0.66f, 3}, 1);
  const Bvh bvh = BuildBvh(s.mesh);
  const std::vector<RenderJob> jobs = {
      {Camera(80, 60, DoubleSphereModel{30, 30, 40, 30, -0.2, 0.6}), Eigen::Isometry3d(RotationFromYawPitchRoll(4, -3, 2).transpose())},
      {Camera::Equirect(128, 64), Eigen::Isometry3d(RotationFromYawPitchRoll(-7, 5, 0).transpose())}};
  Renderer renderer(ctx());
  Raycaster raycaster(ctx());
  const Renderer::SceneData data = renderer.Upload(s, bvh);
  const Raycaster::Scene rs = raycaster.Upload(bvh);
  std::vector<RaycastJob> rjobs;
  for (const RenderJob& j : jobs) rjobs.push_back({j.camera, j.cam_from_world});
  const size_t imports = gpu::HostImportsMade();
  const std::vector<RenderResult> r = renderer.Run(data, jobs, testing::UnlitOptions());
  // Where the device can import host memory, the depth maps are written in place (no download).
  if (ctx().host_import_alignment() != 0) {
    EXPECT_EQ(gpu::HostImportsMade() - imports, jobs.size());
  }
  EXPECT_EQ(gpu::LiveHostImports(), 0u);
  const std::vector<RaycastResult> d = raycaster.Run(rs, rjobs);
  for (size_t j = 0; j < jobs.size(); ++j) {
    ASSERT_EQ(r[j].depth.data, d[j].depth.data) << "job " << j;
    ASSERT_EQ(r[j].mask.data, d[j].mask.data) << "job " << j;
    int red = 0;
    for (int y = 0; y < r[j].rgb.height; ++y)
      for (int x = 0; x < r[j].rgb.width; ++x) {
        if (!r[j].mask.at<uint8_t>(x, y, 0)) continue;
        const bool near = d[j].triangle[size_t(y) * r[j].rgb.width + x] >= 2;
        const bool is_red = r[j].rgb.at<uint8_t>(x, y, 1) == 0;
        ASSERT_EQ(near, is_red) << "job " << j << " pixel " << x << "," << y;
        red += is_red;
      }
    EXPECT_GT(red, 30) << "job " << j;
  }
}

// RendererOptions::import_host_memory = false downloads every output instead of writing the depth
// in place and reading the RGBA where it lies: the same bytes, and no import made.
TEST_F(RenderGpu, DownloadedOutputsEqualTheInPlaceOnes) {
  const Scene s = TestRoom();
  const Bvh bvh = BuildBvh(s.mesh);
  const std::vector<RenderJob> jobs = {
      {Camera::Equirect(96, 48), Eigen::Isometry3d(RotationFromYawPitchRoll(10, 0, 0).transpose())},
      {Camera(64, 48, DoubleSphereModel{25, 25, 32, 24, -0.2, 0.6}), Eigen::Isometry3d(RotationFromYawPitchRoll(-30, 8, 0).transpose())}};
  Renderer in_place(ctx());
  Renderer copied(ctx(), {.import_host_memory = false});
  const Renderer::SceneData a = in_place.Upload(s, bvh);
  const Renderer::SceneData b = copied.Upload(s, bvh);
  const size_t imports = gpu::HostImportsMade();
  const std::vector<RenderResult> rc = copied.Run(b, jobs);
  EXPECT_EQ(gpu::HostImportsMade(), imports);
  const std::vector<RenderResult> ri = in_place.Run(a, jobs);
  if (ctx().host_import_alignment() != 0) {
    EXPECT_EQ(gpu::HostImportsMade() - imports, jobs.size());
  }
  EXPECT_EQ(gpu::LiveHostImports(), 0u);
  for (size_t j = 0; j < jobs.size(); ++j) {
    EXPECT_EQ(rc[j].rgb.data, ri[j].rgb.data) << "job " << j;
    EXPECT_EQ(rc[j].mask.data, ri[j].mask.data) << "job " << j;
    EXPECT_EQ(rc[j].depth.data, ri[j].depth.data) << "job " << j;
    size_t hits = 0;
    for (size_t i = 0; i < ri[j].mask.data.size(); ++i) hits += ri[j].mask.data[i] != std::byte{0};
    EXPECT_GT(hits, ri[j].mask.data.size() / 2) << "job " << j;  // the room is around the camera
  }
}

// The analytic light scenes of render_test.cpp on the GPU: a soft shadow (a 16 x 16-sample area
// light behind a half-plane occluder) and a spot cone on one floor, the same as RenderCpu's.
TEST_F(RenderGpu, SpotAndAreaLightsMatchTheCpuReference) {
  Scene s = testing::PenumbraScene();
  Light spot;
  spot.kind = Light::Kind::Spot;
  spot.position = Vector3f(1.f, 0.5f, 2.f);
  spot.direction = Vector3f(0.1f, 0.2f, 1.f).normalized();
  spot.inner_cone = 0.2f;
  spot.outer_cone = 0.45f;
  spot.intensity = 3.f;
  s.lights.push_back(spot);
  const Bvh bvh = BuildBvh(s.mesh);
  const Eigen::Isometry3d cam_from_world = testing::LookAt({3, 0, 2}, {0, 0, 4});  // as the CPU test
  const std::vector<RenderJob> jobs = {{Camera(128, 32, PinholeModel{240, 240, 64, 16}), cam_from_world},
                                       {Camera::Equirect(64, 32), cam_from_world}};
  Renderer renderer(ctx());
  const Renderer::SceneData data = renderer.Upload(s, bvh);
  const RenderOptions o = testing::LitOptions();
  const std::vector<RenderResult> gpu = renderer.Run(data, jobs, o);
  for (size_t j = 0; j < jobs.size(); ++j) {
    const RenderResult cpu = RenderCpu(s, bvh, jobs[j], o);
    int max_diff = 0, lit = 0;
    for (size_t i = 0; i < cpu.rgb.byte_size(); ++i) {
      max_diff = std::max(max_diff, std::abs(int(gpu[j].rgb.ptr<uint8_t>()[i]) - int(cpu.rgb.ptr<uint8_t>()[i])));
      lit += cpu.rgb.ptr<uint8_t>()[i] > 0;
    }
    std::printf("job %zu: max diff %d over %d lit channels\n", j, max_diff, lit);
    EXPECT_GT(lit, 300) << "job " << j;
    EXPECT_LE(max_diff, 1) << "job " << j;  // identical on lavapipe; 1 for other drivers' last bits
    EXPECT_EQ(gpu[j].mask.data, cpu.mask.data) << "job " << j;
  }
}

TEST_F(RenderGpu, EmptyBatchAndBadOptions) {
  Scene s;
  s.materials = {Flat({1, 1, 1})};
  AddQuad(s, {-1, -1, 2}, {1, -1, 2}, {1, 1, 2}, {-1, 1, 2}, 0);
  const Bvh bvh = BuildBvh(s.mesh);
  Renderer renderer(ctx());
  const Renderer::SceneData data = renderer.Upload(s, bvh);
  EXPECT_GT(data.device_bytes(), 0u);
  EXPECT_TRUE(renderer.Run(data, {}).empty());
  RenderOptions o;
  o.lighting.exposure = -1;
  const RenderJob job{Camera::Equirect(8, 4), Eigen::Isometry3d::Identity()};
  EXPECT_THROW(renderer.Run(data, std::span(&job, 1), o), std::invalid_argument);
  EXPECT_THROW(renderer.Run(Renderer::SceneData{}, std::span(&job, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
