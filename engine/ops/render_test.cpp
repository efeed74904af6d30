// RenderCpu (engine/ops/render.h) against analytic renderings computed here, independently of the
// renderer: ray-plane / ray-sphere intersections in double, the texture's continuous function, the
// Lambert and inverse-square laws.
#include "engine/ops/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/core/rotation.h"
#include "engine/ops/raycast.h"
#include "engine/ops/render_test_util.h"

namespace vircam {
namespace {

using testing::AddQuad;
using testing::Flat;
using testing::LinearToSrgb;
using testing::ToU8;
using Eigen::Vector3d;
using Eigen::Vector3f;

Camera TestPinhole(int w = 64, int h = 48, double f = 50) { return Camera(w, h, PinholeModel{f, f, w / 2.0, h / 2.0}); }

// A plane z = 4 in front of a camera at the origin looking along +z.
Scene FacingPlane(const Vector3f& albedo) {
  Scene s;
  s.materials.push_back(Flat(albedo));
  AddQuad(s, {-10, -10, 4}, {10, -10, 4}, {10, 10, 4}, {-10, 10, 4}, 0);
  return s;
}

// The world ray of pixel centre (x, y), in double.
Vector3d WorldRay(const RenderJob& job, int x, int y) {
  const auto r = job.camera.unproject({x + 0.5, y + 0.5});
  return r ? Vector3d(job.cam_from_world.linear().transpose() * *r) : Vector3d::Zero();
}
Vector3d Center(const RenderJob& job) { return job.cam_from_world.inverse().translation(); }

TEST(RenderCpu, DirectionalLightOnAPlaneIsLambert) {
  const Vector3f albedo(0.5f, 0.4f, 0.3f);
  Scene s = FacingPlane(albedo);
  const Bvh bvh = BuildBvh(s.mesh);
  RenderOptions o;
  o.lighting.tone = ToneCurve::Clamp;
  o.lighting.ambient = Vector3f::Constant(0.1f);
  Light sun;
  sun.direction = Vector3f(0.3f, 0.2f, 1.f).normalized();  // travels away from the camera, onto the plane's lit side
  sun.intensity = 0.6f;
  sun.color = Vector3f(1.f, 0.9f, 0.8f);
  o.lighting.extra_lights = {sun};
  const RenderJob job{TestPinhole(), Eigen::Isometry3d::Identity()};
  const RenderResult r = RenderCpu(s, bvh, job, o);
  const float cos_i = sun.direction.z();  // the plane's normal towards the light is -z; l = -direction
  for (int k = 0; k < 3; ++k) {
    const uint8_t want = ToU8(LinearToSrgb(albedo[k] * (0.1f + sun.color[k] * sun.intensity * cos_i)));
    for (int y = 0; y < 48; y += 7)
      for (int x = 0; x < 64; x += 5) EXPECT_NEAR(r.rgb.at<uint8_t>(x, y, k), want, 1) << x << "," << y << " ch " << k;
  }
  EXPECT_EQ(r.mask.at<uint8_t>(10, 10, 0), 255);
}

TEST(RenderCpu, PointLightFallsOffWithTheSquareOfTheDistance) {
  const Vector3f albedo(0.9f, 0.9f, 0.9f);
  Scene s = FacingPlane(albedo);
  Light lamp;
  lamp.kind = Light::Kind::Point;
  lamp.position = Vector3f(0.5f, -0.3f, 2.f);
  lamp.intensity = 3.f;
  s.lights = {lamp};  // the scene's own light this time
  const Bvh bvh = BuildBvh(s.mesh);
  RenderOptions o;
  o.lighting.tone = ToneCurve::Clamp;
  o.lighting.ambient = Vector3f::Zero();
  const RenderJob job{TestPinhole(), Eigen::Isometry3d::Identity()};
  const RenderResult r = RenderCpu(s, bvh, job, o);
  int checked = 0;
  for (int y = 0; y < 48; y += 3)
    for (int x = 0; x < 64; x += 3) {
      const Vector3d d = WorldRay(job, x, y);
      const Vector3d p = d * (4.0 / d.z());
      const Vector3d to_l = lamp.position.cast<double>() - p;
      const double dist = to_l.norm();
      const double e = lamp.intensity / (dist * dist) * (to_l.z() < 0 ? -to_l.z() / dist : 0.0);
      EXPECT_NEAR(r.rgb.at<uint8_t>(x, y, 0), ToU8(LinearToSrgb(float(0.9 * e))), 1) << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 300);
}

TEST(RenderCpu, VertexColoursEmissiveAndToneCurves) {
  Scene s = FacingPlane({0.8f, 0.8f, 0.8f});
  s.mesh.colors.assign(s.mesh.vertex_count(), Eigen::Vector4f(0.5f, 1.f, 0.25f, 1.f));
  s.materials[0].emissive = Vector3f(0.1f, 0.2f, 0.3f);
  const Bvh bvh = BuildBvh(s.mesh);
  RenderOptions o = testing::UnlitOptions();
  o.lighting.ambient = Vector3f::Constant(0.5f);
  const RenderJob job{TestPinhole(16, 12, 12), Eigen::Isometry3d::Identity()};
  const Vector3f lin(0.1f + 0.8f * 0.5f * 0.5f, 0.2f + 0.8f * 1.f * 0.5f, 0.3f + 0.8f * 0.25f * 0.5f);
  RenderResult r = RenderCpu(s, bvh, job, o);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.rgb.at<uint8_t>(7, 5, k), ToU8(LinearToSrgb(lin[k])), 1) << k;
  o.lighting.tone = ToneCurve::Reinhard;
  o.lighting.exposure = 2.f;
  r = RenderCpu(s, bvh, job, o);
  for (int k = 0; k < 3; ++k) {
    const float x = 2.f * lin[k];
    EXPECT_NEAR(r.rgb.at<uint8_t>(7, 5, k), ToU8(LinearToSrgb(x / (1 + x))), 1) << k;
  }
  o.lighting.tone = ToneCurve::Filmic;
  r = RenderCpu(s, bvh, job, o);
  for (int k = 0; k < 3; ++k) {
    const float x = 2.f * lin[k];
    const float aces = std::min(1.f, x * (2.51f * x + 0.03f) / (x * (2.43f * x + 0.59f) + 0.14f));
    EXPECT_NEAR(r.rgb.at<uint8_t>(7, 5, k), ToU8(LinearToSrgb(aces)), 1) << k;
  }
}

// The smooth test texture: linear RGB as a function of (u, v).
Vector3f Smooth(float u, float v) {
  const float pi = float(M_PI);
  return {0.5f + 0.35f * std::sin(2 * pi * u) * std::sin(pi * v), 0.5f + 0.35f * std::cos(pi * v),
          0.3f + 0.2f * std::cos(2 * pi * u) * std::sin(pi * v)};
}

TEST(RenderCpu, TexturedPlaneMatchesTheAnalyticRendering) {
  Scene s;
  s.textures.push_back(testing::MakeTexture(128, 128, Smooth));
  s.materials.push_back(Flat(Vector3f::Ones(), 0));
  AddQuad(s, {-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, 2, 0}, 0);  // uv = ((x + 2) / 4, (y + 2) / 4)
  const Bvh bvh = BuildBvh(s.mesh);
  RenderJob job{TestPinhole(96, 72, 70), Eigen::Isometry3d::Identity()};
  // Camera at (0.3, -0.2, -3) looking at the plane, turned 8 degrees right and tilted 5 up.
  const Eigen::Matrix3d world_from_cam = RotationFromYawPitchRoll(8, 5, 3);
  job.cam_from_world = Eigen::Isometry3d(world_from_cam.transpose());
  job.cam_from_world.translation() = -(world_from_cam.transpose() * Vector3d(0.3, -0.2, -3));
  const RenderResult r = RenderCpu(s, bvh, job, testing::UnlitOptions());
  Image want(96, 72, 3, PixelType::U8);
  Image use(96, 72, 1, PixelType::U8);
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x) {
      const Vector3d d = WorldRay(job, x, y), c = Center(job);
      const Vector3d p = c + d * (-c.z() / d.z());
      if (std::abs(p.x()) > 1.95 || std::abs(p.y()) > 1.95) continue;  // off the quad or on its edge
      use.at<uint8_t>(x, y, 0) = 1;
      const Vector3f f = Smooth(float((p.x() + 2) / 4), float((p.y() + 2) / 4));
      for (int k = 0; k < 3; ++k) want.at<uint8_t>(x, y, k) = ToU8(LinearToSrgb(f[k]));
    }
  const double psnr = testing::Psnr(r.rgb, want, [&](int x, int y) { return use.at<uint8_t>(x, y, 0) != 0; });
  std::printf("textured plane vs analytic: PSNR %.1f dB\n", psnr);
  EXPECT_GE(psnr, 50.0);  // measured 56.3 dB
}

TEST(RenderCpu, TexturedSphereMatchesTheAnalyticRendering) {
  Scene s;
  s.mesh = testing::MakeTexturedSphere(5.f, 48, 96);
  s.triangle_material.assign(s.mesh.triangle_count(), 0);
  s.textures.push_back(testing::MakeTexture(256, 128, Smooth));
  s.materials.push_back(Flat(Vector3f::Ones(), 0));
  const Bvh bvh = BuildBvh(s.mesh);
  // An equirect at the centre, rotated: each pixel sees the texture at its world ray's lon / lat.
  RenderJob job{Camera::Equirect(128, 64), Eigen::Isometry3d(RotationFromYawPitchRoll(30, -20, 10).transpose())};
  const RenderResult r = RenderCpu(s, bvh, job, testing::UnlitOptions());
  Image want(128, 64, 3, PixelType::U8);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 128; ++x) {
      const Vector3d d = WorldRay(job, x, y);
      const double lon = std::atan2(d.x(), d.z()), lat = std::asin(std::clamp(-d.y(), -1.0, 1.0));
      const Vector3f f = Smooth(float(lon / (2 * M_PI) + 0.5), float((M_PI / 2 - lat) / M_PI));
      for (int k = 0; k < 3; ++k) want.at<uint8_t>(x, y, k) = ToU8(LinearToSrgb(f[k]));
    }
  const double psnr = testing::Psnr(r.rgb, want);
  std::printf("textured sphere vs analytic: PSNR %.1f dB\n", psnr);
  EXPECT_GE(psnr, 40.0);  // measured 44.2 dB (the tessellation: uv is linear along chords)
  for (int i = 0; i < 128 * 64; ++i) ASSERT_EQ(r.mask.ptr<uint8_t>()[i], 255);
}

TEST(RenderCpu, DepthIsRaycastDepthAndColourEdgesAreDepthEdges) {
  Scene s;
  s.materials = {Flat({1.f, 1.f, 1.f}), Flat({1.f, 0.f, 0.f})};
  AddQuad(s, {-10, -10, 6}, {10, -10, 6}, {10, 10, 6}, {-10, 10, 6}, 0);  // wall
  AddQuad(s, {-0.73f, -0.41f, 3}, {0.52f, -0.41f, 3}, {0.52f, 0.66f, 3}, {-0.73f, 0.66f, 3}, 1);  // red panel
  const Bvh bvh = BuildBvh(s.mesh);
  for (const DepthKind kind : {DepthKind::Range, DepthKind::Z}) {
    RenderJob job{Camera(80, 60, DoubleSphereModel{30, 30, 40, 30, -0.2, 0.6}),
                  Eigen::Isometry3d(RotationFromYawPitchRoll(4, -3, 2).transpose())};
    RenderOptions o = testing::UnlitOptions();
    o.depth_kind = kind;
    const RenderResult r = RenderCpu(s, bvh, job, o);
    RaycastOptions ro;
    ro.kind = kind;
    const RaycastResult d = RaycastCpu(bvh, RaycastJob{job.camera, job.cam_from_world}, ro);
    ASSERT_EQ(r.depth.data, d.depth.data) << "render depth differs from raycast depth";
    ASSERT_EQ(r.mask.data, d.mask.data);
    int red = 0;
    for (int y = 0; y < 60; ++y)
      for (int x = 0; x < 80; ++x) {
        if (!r.mask.at<uint8_t>(x, y, 0)) continue;
        const bool near = d.triangle[size_t(y) * 80 + x] >= 2;  // the panel's triangles come after the wall's
        const bool is_red = r.rgb.at<uint8_t>(x, y, 1) == 0;
        ASSERT_EQ(near, is_red) << x << "," << y;
        red += is_red;
      }
    EXPECT_GT(red, 50);
  }
}

TEST(RenderCpu, ShadowFallsWhereTheGeometrySays) {
  // Ground y = 2 (y is down), a square occluder at y = 1 over x in [-0.5, 0.5], z in [3.5, 4.5],
  // the sun straight down (+y): the shadow is the occluder's square on the ground.
  Scene s;
  s.materials = {Flat({0.8f, 0.8f, 0.8f})};
  AddQuad(s, {-8, 2, 0}, {8, 2, 0}, {8, 2, 12}, {-8, 2, 12}, 0);
  AddQuad(s, {-0.5f, 1, 3.5f}, {0.5f, 1, 3.5f}, {0.5f, 1, 4.5f}, {-0.5f, 1, 4.5f}, 0);
  const Bvh bvh = BuildBvh(s.mesh);
  RenderOptions o;
  o.lighting.tone = ToneCurve::Clamp;
  o.lighting.ambient = Vector3f::Constant(0.1f);
  Light sun;
  sun.direction = Vector3f(0, 1, 0);
  sun.intensity = 0.8f;
  o.lighting.extra_lights = {sun};
  const RenderJob job{TestPinhole(96, 72, 60), Eigen::Isometry3d(RotationFromYawPitchRoll(0, -35, 0).transpose())};
  const RenderResult r = RenderCpu(s, bvh, job, o);
  const uint8_t lit = ToU8(LinearToSrgb(0.8f * 0.9f)), dark = ToU8(LinearToSrgb(0.8f * 0.1f));
  int n_lit = 0, n_dark = 0;
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x) {
      const Vector3d d = WorldRay(job, x, y);
      if (d.y() <= 0) continue;
      const Vector3d occ = d * (1.0 / d.y()), g = d * (2.0 / d.y());
      if (std::abs(occ.x()) <= 0.52 && occ.z() >= 3.48 && occ.z() <= 4.52) continue;  // sees the occluder (or its edge)
      if (std::abs(g.x()) > 7.9 || g.z() > 11.9) continue;
      const double ex = std::abs(g.x()) - 0.5, ez = std::max(3.5 - g.z(), g.z() - 4.5);
      const double outside = std::max(ex, ez);  // > 0: outside the shadow square, by this much
      if (std::abs(outside) < 0.06) continue;   // the shadow's boundary pixels
      const bool shadow = outside < 0;
      EXPECT_NEAR(r.rgb.at<uint8_t>(x, y, 0), shadow ? dark : lit, 1) << x << "," << y;
      (shadow ? n_dark : n_lit)++;
    }
  EXPECT_GT(n_dark, 40);
  EXPECT_GT(n_lit, 500);
  // Without shadows the same pixels are all lit.
  o.lighting.shadows = false;
  const RenderResult r2 = RenderCpu(s, bvh, job, o);
  EXPECT_NEAR(r2.rgb.at<uint8_t>(48, 60, 0), lit, 1);
}

TEST(RenderCpu, MipmapsAverageAFarCheckerboardToGrey) {
  // 1-texel black/white checks, 64 texels per metre, 20 m away: ~25 texels per pixel.
  Scene s;
  s.textures.push_back(testing::MakeTexture(256, 256, [](float u, float v) {
    const int i = int(u * 256), j = int(v * 256);
    return Vector3f::Constant(((i + j) & 1) ? 1.f : 0.f);
  }));
  s.materials.push_back(Flat(Vector3f::Ones(), 0));
  AddQuad(s, {-20, -20, 20}, {20, -20, 20}, {20, 20, 20}, {-20, 20, 20}, 0, 10.f);
  const Bvh bvh = BuildBvh(s.mesh);
  const RenderJob job{TestPinhole(64, 48, 50), Eigen::Isometry3d::Identity()};
  RenderOptions o = testing::UnlitOptions();
  auto stats = [&](const RenderResult& r, double& mean, double& sd) {
    double sum = 0, sum2 = 0;
    for (int i = 0; i < 64 * 48; ++i) {
      const double v = r.rgb.ptr<uint8_t>()[3 * i];
      sum += v, sum2 += v * v;
    }
    mean = sum / (64 * 48);
    sd = std::sqrt(std::max(0.0, sum2 / (64 * 48) - mean * mean));
  };
  double mean, sd;
  stats(RenderCpu(s, bvh, job, o), mean, sd);
  const double grey = 255.0 * LinearToSrgb(0.5f);  // the linear average of black and white
  EXPECT_NEAR(mean, grey, 4.0);
  EXPECT_LT(sd, 3.0);
  o.mipmaps = false;  // bilinear from level 0: aliasing
  double mean_b, sd_b;
  stats(RenderCpu(s, bvh, job, o), mean_b, sd_b);
  std::printf("far checkerboard: mip-mapped mean %.1f sd %.2f, bilinear mean %.1f sd %.2f (grey %.1f)\n", mean, sd, mean_b,
              sd_b, grey);
  EXPECT_GT(sd_b, 20.0) << "expected bilinear to alias (mean " << mean_b << ")";
}

TEST(RenderCpu, BadOptionsAndScenesAreRejected) {
  Scene s = FacingPlane({0.5f, 0.5f, 0.5f});
  const Bvh bvh = BuildBvh(s.mesh);
  const RenderJob job{TestPinhole(8, 6, 6), Eigen::Isometry3d::Identity()};
  RenderOptions o;
  o.lighting.exposure = -1.f;
  EXPECT_THROW(RenderCpu(s, bvh, job, o), std::invalid_argument);
  o = {};
  o.background = Vector3f(2, 0, 0);
  EXPECT_THROW(RenderCpu(s, bvh, job, o), std::invalid_argument);
  Scene bad = s;
  bad.triangle_material[1] = 3;
  EXPECT_THROW(RenderCpu(bad, bvh, job), std::invalid_argument);
  bad = s;
  bad.materials[0].base_color_texture = 0;  // no textures
  EXPECT_THROW(RenderCpu(bad, bvh, job), std::invalid_argument);
  bad = s;
  bad.mesh.uvs.pop_back();
  EXPECT_THROW(RenderCpu(bad, bvh, job), std::invalid_argument);
  // A background colour where nothing is hit.
  o = {};
  o.background = Vector3f(0, 0.5f, 1);
  Scene small;
  small.materials.push_back(Flat({1, 1, 1}));
  AddQuad(small, {-0.1f, -0.1f, 4}, {0.1f, -0.1f, 4}, {0.1f, 0.1f, 4}, {-0.1f, 0.1f, 4}, 0);
  const RenderResult r = RenderCpu(small, BuildBvh(small.mesh), job, o);
  EXPECT_EQ(r.mask.at<uint8_t>(0, 0, 0), 0);
  EXPECT_EQ(r.rgb.at<uint8_t>(0, 0, 1), 128);
  EXPECT_EQ(r.rgb.at<uint8_t>(0, 0, 2), 255);
  EXPECT_EQ(r.depth.at<float>(0, 0, 0), 0.f);
}

}  // namespace
}  // namespace vircam
