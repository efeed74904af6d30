#pragma once
// Small scenes for the render tests (CPU and GPU), each with what an independent analytic
// rendering needs to know about it.
#include <cmath>
#include <functional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/image.h"
#include "engine/core/scene.h"
#include "engine/ops/render.h"

namespace vircam::testing {

inline float SrgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }
inline float LinearToSrgb(float c) {
  c = std::clamp(c, 0.f, 1.f);
  return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}
inline uint8_t ToU8(float display) { return uint8_t(std::lround(std::clamp(display, 0.f, 1.f) * 255.f)); }

// A w x h sRGB texture whose texel (i, j) holds linear value f(u, v) at its centre.
inline Texture MakeTexture(int w, int h, const std::function<Eigen::Vector3f(float, float)>& f) {
  Texture t;
  t.name = "test";
  t.image = Image(w, h, 3, PixelType::U8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3f c = f((float(x) + 0.5f) / float(w), (float(y) + 0.5f) / float(h));
      for (int k = 0; k < 3; ++k) t.image.at<uint8_t>(x, y, k) = ToU8(LinearToSrgb(c[k]));
    }
  return t;
}

// Appends the quad a, b, c, d (counter-clockwise) with UVs (0,0) (s,0) (s,s) (0,s) scaled by
// `uv_scale`, material `material`, split into n x n cells.
inline void AddQuad(Scene& s, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                    const Eigen::Vector3f& d, uint32_t material, float uv_scale = 1.f, int n = 1) {
  Mesh q;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const float u = float(i) / float(n), v = float(j) / float(n);
      q.positions.push_back((1 - v) * ((1 - u) * a + u * b) + v * ((1 - u) * d + u * c));
      q.uvs.emplace_back(u * uv_scale, v * uv_scale);
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t p = uint32_t(j * (n + 1) + i);
      q.triangles.push_back({p, p + 1, p + uint32_t(n) + 2});
      q.triangles.push_back({p, p + uint32_t(n) + 2, p + uint32_t(n) + 1});
    }
  if (s.mesh.triangles.empty()) {
    s.mesh = q;
  } else {
    if (s.mesh.uvs.size() != s.mesh.positions.size()) s.mesh.uvs.assign(s.mesh.positions.size(), Eigen::Vector2f::Zero());
    s.mesh.Append(q);
  }
  s.triangle_material.resize(s.mesh.triangles.size(), material);
}

inline Material Flat(const Eigen::Vector3f& albedo, int texture = -1) {
  Material m;
  m.base_color = Eigen::Vector4f(albedo.x(), albedo.y(), albedo.z(), 1.f);
  m.base_color_texture = texture;
  return m;
}

// Lighting that shows the albedo as is: ambient 1, no lights, linear tone curve.
inline RenderOptions UnlitOptions() {
  RenderOptions o;
  o.lighting.ambient = Eigen::Vector3f::Ones();
  o.lighting.use_scene_lights = false;
  o.lighting.shadows = false;
  o.lighting.tone = ToneCurve::Clamp;
  return o;
}

// Lighting by the scene's (or the test's) lights alone: no ambient, clamp tone curve, shadows on.
inline RenderOptions LitOptions() {
  RenderOptions o;
  o.lighting.tone = ToneCurve::Clamp;
  o.lighting.ambient = Eigen::Vector3f::Zero();
  return o;
}

// A camera at `center` looking at `target` (image y roughly along world +y).
inline Eigen::Isometry3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - center).normalized(), x = Eigen::Vector3d(0, 1, 0).cross(z).normalized();
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, z.cross(x), z;
  Eigen::Isometry3d cam_from_world(world_from_cam.transpose());
  cam_from_world.translation() = -(world_from_cam.transpose() * center);
  return cam_from_world;
}

// The soft-shadow scene: a floor z = 4, a half-plane occluder z = 2.5 over x < 0, and a 1 x 1 m
// area light at z = 1 (16 x 16 samples, intensity 6) emitting towards the floor
// (render_test.cpp, AreaLightPenumbraMatchesTheGeometry, has the geometry).
inline Scene PenumbraScene() {
  Scene s;
  s.materials = {Flat({0.8f, 0.8f, 0.8f})};
  AddQuad(s, {-10, -10, 4}, {10, -10, 4}, {10, 10, 4}, {-10, 10, 4}, 0);
  AddQuad(s, {-10, -10, 2.5f}, {0, -10, 2.5f}, {0, 10, 2.5f}, {-10, 10, 2.5f}, 0);
  Light area;
  area.kind = Light::Kind::Area;
  area.position = Eigen::Vector3f(0, 0, 1);
  area.direction = Eigen::Vector3f(0, 0, 1);
  area.width = area.height = 1.f;
  area.intensity = 6.f;
  area.samples = 16;
  s.lights = {area};
  return s;
}

// PSNR (dB) of two 8-bit images of the same size over the pixels where `use` is true.
inline double Psnr(const Image& a, const Image& b, const std::function<bool(int, int)>& use = {}) {
  double se = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (use && !use(x, y)) continue;
      for (int k = 0; k < a.channels; ++k) {
        const double d = double(a.get(x, y, k)) - double(b.get(x, y, k));
        se += d * d;
        ++n;
      }
    }
  if (n == 0) return 0;
  const double mse = se / double(n);
  return mse == 0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

// A UV sphere with texture coordinates u = lon / 2pi + 0.5, v = (pi/2 - lat) / pi (lon, lat as the
// equirect convention of a camera at the centre with identity rotation: docs/conventions.md), a seam of
// duplicated vertices at lon = +-pi.
inline Mesh MakeTexturedSphere(float radius, int rings, int segments) {
  Mesh m;
  for (int j = 0; j <= rings; ++j) {
    const double lat = M_PI / 2 - M_PI * j / rings;
    for (int i = 0; i <= segments; ++i) {
      const double lon = -M_PI + 2 * M_PI * i / segments;
      m.positions.emplace_back(float(radius * std::cos(lat) * std::sin(lon)), float(-radius * std::sin(lat)),
                               float(radius * std::cos(lat) * std::cos(lon)));
      m.uvs.emplace_back(float(i) / float(segments), float(j) / float(rings));
    }
  }
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const uint32_t p = uint32_t(j * (segments + 1) + i), q = p + uint32_t(segments) + 1;
      if (j > 0) m.triangles.push_back({p, p + 1, q + 1});
      if (j < rings - 1) m.triangles.push_back({p, q + 1, q});
    }
  return m;
}

}  // namespace vircam::testing
