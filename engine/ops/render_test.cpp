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
using testing::LitOptions;
using testing::LookAt;
using testing::PenumbraScene;
using testing::SrgbToLinear;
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
  const RenderOptions o = LitOptions();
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

// A spot light (KHR_lights_punctual's cone) on a plane, against the irradiance computed here in
// double from the cone's angles: I / d² · cos(incidence) inside the inner cone, times the
// extension's falloff ((cos a - cos outer) / (cos inner - cos outer))² between the cones, 0 outside.
TEST(RenderCpu, SpotLightFollowsItsConeOnAPlane) {
  const Vector3f albedo(0.9f, 0.9f, 0.9f);
  Scene s = FacingPlane(albedo);
  Light spot;
  spot.kind = Light::Kind::Spot;
  spot.position = Vector3f(0.3f, -0.2f, 1.5f);
  spot.direction = Vector3f(0.15f, -0.1f, 1.f).normalized();
  spot.inner_cone = 0.25f;
  spot.outer_cone = 0.5f;
  spot.intensity = 6.f;
  s.lights = {spot};
  const Bvh bvh = BuildBvh(s.mesh);
  const RenderOptions o = LitOptions();
  const RenderJob job{TestPinhole(), Eigen::Isometry3d::Identity()};
  const RenderResult r = RenderCpu(s, bvh, job, o);
  int inside = 0, falloff = 0, outside = 0;
  const Vector3d axis = spot.direction.cast<double>().normalized();
  for (int y = 0; y < 48; y += 2)
    for (int x = 0; x < 64; x += 2) {
      const Vector3d d = WorldRay(job, x, y);
      const Vector3d p = d * (4.0 / d.z());
      const Vector3d to_l = spot.position.cast<double>() - p;
      const double dist = to_l.norm();
      const double angle = std::acos(std::clamp(-to_l.dot(axis) / dist, -1.0, 1.0));
      double att = 0;
      if (angle <= spot.inner_cone) {
        att = 1, ++inside;
      } else if (angle < spot.outer_cone) {
        const double t = (std::cos(angle) - std::cos(double(spot.outer_cone))) /
                         (std::cos(double(spot.inner_cone)) - std::cos(double(spot.outer_cone)));
        att = t * t, ++falloff;
      } else {
        ++outside;
      }
      const double e = spot.intensity / (dist * dist) * (-to_l.z() / dist) * att;
      EXPECT_NEAR(r.rgb.at<uint8_t>(x, y, 0), ToU8(LinearToSrgb(float(0.9 * e))), 1) << x << "," << y << " angle " << angle;
    }
  EXPECT_GT(inside, 20);
  EXPECT_GT(falloff, 40);
  EXPECT_GT(outside, 100);
  std::printf("spot: %d samples inside the inner cone, %d in the falloff, %d outside\n", inside, falloff, outside);
}

// Lambert's formula for the irradiance from a uniform Lambertian polygon of radiance L at point p
// with unit normal n (vircam's units: E = ∫ L cos θ dω, no 1/π): L/2 · Σ_edges β_i n·Γ_i, β_i
// the angle the edge subtends at p and Γ_i the unit normal of the plane through p and the edge.
double PolygonIrradiance(const std::vector<Vector3d>& poly, const Vector3d& p, const Vector3d& n, double radiance) {
  double sum = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vector3d a = (poly[i] - p).normalized(), b = (poly[(i + 1) % poly.size()] - p).normalized();
    const Vector3d c = a.cross(b);
    if (c.norm() < 1e-15) continue;
    sum += std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * n.dot(c.normalized());
  }
  return radiance * 0.5 * std::abs(sum);
}

// The rectangle x in [x0, x1], y in [y0, y1] at height z.
std::vector<Vector3d> RectXY(double x0, double x1, double y0, double y1, double z) {
  return {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
}

// A rectangular area light parallel to a plane, 16 x 16 samples, against Lambert's closed form
// for the rectangle over every pixel (under the light, beside it, at grazing angles).
TEST(RenderCpu, AreaLightIrradianceIsLambertsPolygonFormula) {
  const Vector3f albedo(0.5f, 0.5f, 0.5f);
  Scene s = FacingPlane(albedo);  // z = 4, lit side towards -z
  Light area;
  area.kind = Light::Kind::Area;
  area.position = Vector3f(0.4f, -0.3f, 2.5f);
  area.direction = Vector3f(0, 0, 1);  // emits towards the plane
  area.right = Vector3f(1, 0, 0);
  area.width = 1.2f;
  area.height = 0.8f;
  area.intensity = 1.5f;
  area.samples = 16;
  s.lights = {area};
  const Bvh bvh = BuildBvh(s.mesh);
  const RenderOptions o = LitOptions();
  const RenderJob job{TestPinhole(), Eigen::Isometry3d::Identity()};
  const RenderResult r = RenderCpu(s, bvh, job, o);
  const std::vector<Vector3d> rect = RectXY(-0.2, 1.0, -0.7, 0.1, 2.5);
  double worst = 0, peak = 0;
  for (int y = 0; y < 48; y += 2)
    for (int x = 0; x < 64; x += 2) {
      const Vector3d d = WorldRay(job, x, y);
      const Vector3d p = d * (4.0 / d.z());
      const double e = PolygonIrradiance(rect, p, Vector3d(0, 0, -1), area.intensity);
      peak = std::max(peak, e);
      const int want = ToU8(LinearToSrgb(float(0.5 * e)));
      worst = std::max(worst, std::abs(double(r.rgb.at<uint8_t>(x, y, 0)) - want));
      EXPECT_NEAR(r.rgb.at<uint8_t>(x, y, 0), want, 1) << x << "," << y << " E " << e;
    }
  std::printf("area light vs Lambert's formula: peak E %.3f, worst difference %.0f (8-bit)\n", peak, worst);
  EXPECT_GT(peak, 0.3);
  // The back of the light emits nothing: turned away, the plane gets only ambient (0).
  s.lights[0].direction = Vector3f(0, 0, -1);
  const RenderResult back = RenderCpu(s, bvh, job, o);
  for (int i = 0; i < 64 * 48 * 3; ++i) ASSERT_EQ(back.rgb.ptr<uint8_t>()[i], 0);
}

// Soft shadow: a 1 x 1 m light at z = 1 emitting towards a floor z = 4, a half-plane occluder
// z = 2.5 over x < 0. From floor point x_f the light is hidden where x_s < -x_f (the segment
// crosses z = 2.5 at (x_f + x_s) / 2), so the umbra is x_f < -0.5, full light x_f > 0.5, and the
// penumbra in between is 1 m wide (= width · 1.5 / 1.5); the irradiance there is Lambert's formula
// for the visible part of the rectangle, to within the 16-sample stratification (1/16 of the light).
TEST(RenderCpu, AreaLightPenumbraMatchesTheGeometry) {
  const Scene s = PenumbraScene();
  const Light& area = s.lights[0];
  const Bvh bvh = BuildBvh(s.mesh);
  const RenderOptions o = LitOptions();
  // Seen obliquely from x = 3, under the occluder's edge: no camera ray crosses the occluder.
  // A narrow view (a pixel covers ~3 cm of floor along x) over floor x in about [-0.9, 0.9].
  const RenderJob job{Camera(128, 32, PinholeModel{240, 240, 64, 16}), LookAt({3, 0, 2}, {0, 0, 4})};
  const RenderResult r = RenderCpu(s, bvh, job, o);
  const Vector3d c = Center(job);
  const double full = PolygonIrradiance(RectXY(-0.5, 0.5, -0.5, 0.5, 1), {0, 0, 4}, {0, 0, -1}, area.intensity);
  int umbra = 0, penumbra = 0, lit = 0;
  double lo_soft = INFINITY, hi_soft = -INFINITY;  // the floor's x range of partly lit pixels
  for (int y = 0; y < job.camera.height(); ++y)
    for (int x = 0; x < job.camera.width(); ++x) {
      if (!r.mask.at<uint8_t>(x, y, 0)) continue;
      const Vector3d p = c + double(r.depth.at<float>(x, y, 0)) * WorldRay(job, x, y);
      if (std::abs(p.z() - 4) > 1e-3 || std::abs(p.y()) > 1.5) continue;  // the floor near the light
      const double x0 = std::clamp(-p.x(), -0.5, 0.5);
      const double e = x0 >= 0.5 ? 0.0 : PolygonIrradiance(RectXY(x0, 0.5, -0.5, 0.5, 1), p, {0, 0, -1}, area.intensity);
      const double got = SrgbToLinear(r.rgb.at<uint8_t>(x, y, 0) / 255.f) / 0.8;
      const double tol = full / 16 + 0.01;  // one column of samples, and the 8-bit rounding
      EXPECT_NEAR(got, e, tol) << x << "," << y << " floor x " << p.x();
      if (p.x() < -0.5) {
        ++umbra;
        EXPECT_EQ(r.rgb.at<uint8_t>(x, y, 0), 0) << "umbra at floor x " << p.x();
      } else if (p.x() > 0.5) {
        ++lit;
      } else {
        ++penumbra;
      }
      if (got > 0.002 && got < PolygonIrradiance(RectXY(-0.5, 0.5, -0.5, 0.5, 1), p, {0, 0, -1}, area.intensity) - 0.01) {
        lo_soft = std::min(lo_soft, p.x());
        hi_soft = std::max(hi_soft, p.x());
      }
    }
  std::printf("area light penumbra: %d umbra, %d penumbra, %d lit floor pixels; partly lit floor x in [%.3f, %.3f] "
              "(geometry: [-0.5, 0.5])\n", umbra, penumbra, lit, lo_soft, hi_soft);
  EXPECT_GT(umbra, 200);
  EXPECT_GT(penumbra, 500);
  EXPECT_GT(lit, 200);
  // The partly lit band is the geometric penumbra, to within half a sample cell (1/32 m: the
  // outermost samples sit 1/32 m inside the light's edges) plus a pixel's footprint (~3 cm).
  EXPECT_NEAR(lo_soft, -0.5, 0.07);
  EXPECT_NEAR(hi_soft, 0.5, 0.07);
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
  // Lights the extension or the sampler cannot take.
  auto light_throws = [&](const Light& l) {
    RenderOptions lo;
    lo.lighting.extra_lights = {l};
    EXPECT_THROW(RenderCpu(s, bvh, job, lo), std::invalid_argument);
  };
  Light spot;
  spot.kind = Light::Kind::Spot;
  spot.inner_cone = 0.5f, spot.outer_cone = 0.4f;
  light_throws(spot);
  spot.inner_cone = 0.f, spot.outer_cone = 2.f;  // > pi/2
  light_throws(spot);
  Light area;
  area.kind = Light::Kind::Area;
  area.samples = 0;
  light_throws(area);
  area.samples = 4, area.width = 0.f;
  light_throws(area);
  area.width = 1.f, area.right = area.direction;  // no second axis
  light_throws(area);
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
