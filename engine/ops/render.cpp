// Shaded rendering (engine/ops/render.h): the scene flattened into the arrays the kernel reads
// (Flatten, shared by the CPU reference and the upload, so both shade the very same data), the
// CPU reference, and the GPU Renderer.
#include "engine/ops/render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>

#include "engine/core/shared_math.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/shaders.h"

namespace vircam {

namespace shared::f32 {
#include "shaders/shared/render_math.h"
#include "shaders/shared/render_layout.h"
}  // namespace shared::f32

std::string_view ToneCurveName(ToneCurve t) {
  switch (t) {
    case ToneCurve::Clamp: return "clamp";
    case ToneCurve::Reinhard: return "reinhard";
    case ToneCurve::Filmic: return "filmic";
  }
  return "?";
}
std::optional<ToneCurve> ToneCurveFromName(std::string_view s) {
  if (s == "clamp") return ToneCurve::Clamp;
  if (s == "reinhard") return ToneCurve::Reinhard;
  if (s == "filmic") return ToneCurve::Filmic;
  return std::nullopt;
}

namespace {
bool Finite(const Eigen::Vector3f& v) { return v.allFinite(); }
void CheckLight(const Light& l, const std::string& what) {
  if (!Finite(l.color) || (l.color.array() < 0.f).any()) throw std::invalid_argument(what + ": colour must be finite and >= 0");
  if (!std::isfinite(l.intensity) || l.intensity < 0.f) throw std::invalid_argument(what + ": intensity must be finite and >= 0");
  if (l.kind == Light::Kind::Directional && !(l.direction.allFinite() && l.direction.norm() > 1e-6f))
    throw std::invalid_argument(what + ": a directional light needs a non-zero direction");
  if (l.kind != Light::Kind::Directional && !Finite(l.position)) throw std::invalid_argument(what + ": position must be finite");
  if (!std::isfinite(l.range) || l.range < 0.f) throw std::invalid_argument(what + ": range must be finite and >= 0");
  if (l.kind == Light::Kind::Spot) {
    if (!(l.direction.allFinite() && l.direction.norm() > 1e-6f)) throw std::invalid_argument(what + ": a spot light needs a non-zero direction");
    if (!(l.inner_cone >= 0.f && l.inner_cone < l.outer_cone && l.outer_cone <= float(M_PI / 2) + 1e-6f))
      throw std::invalid_argument(what + ": a spot light needs 0 <= inner cone < outer cone <= pi/2 (has " +
                                  std::to_string(l.inner_cone) + ", " + std::to_string(l.outer_cone) + ")");
  }
  if (l.kind == Light::Kind::Area) {
    if (!(l.direction.allFinite() && l.direction.norm() > 1e-6f)) throw std::invalid_argument(what + ": an area light needs a non-zero normal (direction)");
    const Eigen::Vector3f n = l.direction.normalized();
    if (!(l.right.allFinite() && (l.right - n * n.dot(l.right)).norm() > 1e-6f * l.right.norm() && l.right.norm() > 1e-6f))
      throw std::invalid_argument(what + ": an area light's right axis must be non-zero and not along its normal");
    if (!(std::isfinite(l.width) && std::isfinite(l.height) && l.width > 0.f && l.height > 0.f))
      throw std::invalid_argument(what + ": an area light's width and height must be finite and > 0");
    if (l.samples < 1 || l.samples > 16) throw std::invalid_argument(what + ": an area light's samples per side must be 1..16 (has " + std::to_string(l.samples) + ")");
  }
}
}  // namespace

void RenderLighting::Check() const {
  if (!Finite(ambient) || (ambient.array() < 0.f).any())
    throw std::invalid_argument("render: ambient must be finite and >= 0");
  if (!std::isfinite(exposure) || exposure < 0.f) throw std::invalid_argument("render: exposure must be finite and >= 0");
  for (size_t i = 0; i < extra_lights.size(); ++i) CheckLight(extra_lights[i], "render: extra light " + std::to_string(i));
}

void RenderOptions::Check() const {
  lighting.Check();
  if (!Finite(background) || (background.array() < 0.f).any() || (background.array() > 1.f).any())
    throw std::invalid_argument("render: background colour must be in [0, 1]");
}

namespace render_detail {

// The scene as flat arrays of 16-byte texels (uvec4), in the layout of shaders/render.comp:
//   tris (2 per mesh triangle): (i0, i1, i2, material), (geometric normal xyz, lod_base) [floats as bits]
//   verts (2 per vertex): (normal xyz, u), (v, colour as RGBA8 linear unorm, 0, 0)
//   materials (2 each): (base colour rgba), (emissive rgb, texture index or kNone)
//   tex_info: per texture (first level entry, level count, w0, h0), then per level (texel offset, w, h, 0)
//   texels: RGBA8 sRGB-encoded, every level of every texture one after the other
//   lights (3 each): (kind, casts shadows, range, 0), (colour * intensity rgb, 0), (position or direction xyz, 0)
using Texel = std::array<uint32_t, 4>;
constexpr uint32_t kNone = 0xffffffffu;

struct Flat {
  std::vector<Texel> tris, verts, materials, tex_info;
  std::vector<uint32_t> texels;
  uint32_t texture_count = 0;
  bool has_normals = false;
};

uint32_t Bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float Float(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
uint32_t PackUnorm4(const Eigen::Vector4f& c) {
  uint32_t r = 0;
  for (int k = 0; k < 4; ++k) r |= uint32_t(std::lround(std::clamp(c[k], 0.f, 1.f) * 255.f)) << (8 * k);
  return r;
}
float Unorm(uint32_t packed, int k) { return float((packed >> (8 * k)) & 0xffu) / 255.f; }

// The lights a render uses, in world frame, as the kernel reads them (render_layout.h).
std::vector<Texel> FlattenLights(const std::vector<Light>& scene_lights, const RenderLighting& lighting) {
  std::vector<Texel> out;
  auto add = [&](const Light& l) {
    uint32_t kind = RENDER_LIGHT_POINT, samples = 1;
    Eigen::Vector3f e = l.color * l.intensity;
    Eigen::Vector3f q = l.position, axis = Eigen::Vector3f::Zero(), eu = axis, ev = axis;
    float scale = 0.f, offset = 0.f;
    switch (l.kind) {
      case Light::Kind::Directional:
        kind = RENDER_LIGHT_DIRECTIONAL;
        q = l.direction.normalized();
        break;
      case Light::Kind::Point: break;
      case Light::Kind::Spot: {
        kind = RENDER_LIGHT_SPOT;
        axis = l.direction.normalized();
        const float ci = std::cos(l.inner_cone), co = std::cos(l.outer_cone);
        scale = 1.f / std::max(0.001f, ci - co);
        offset = -co * scale;
        break;
      }
      case Light::Kind::Area: {
        kind = RENDER_LIGHT_AREA;
        samples = uint32_t(l.samples);
        axis = l.direction.normalized();
        const Eigen::Vector3f right = (l.right - axis * axis.dot(l.right)).normalized();
        eu = right * (0.5f * l.width);
        ev = right.cross(axis) * (0.5f * l.height);
        e *= l.width * l.height / float(samples * samples);
        break;
      }
    }
    out.push_back({kind, l.casts_shadows ? 1u : 0u, Bits(l.range), samples});
    out.push_back({Bits(e.x()), Bits(e.y()), Bits(e.z()), Bits(scale)});
    out.push_back({Bits(q.x()), Bits(q.y()), Bits(q.z()), Bits(offset)});
    for (const Eigen::Vector3f& v : {axis, eu, ev}) out.push_back({Bits(v.x()), Bits(v.y()), Bits(v.z()), 0u});
  };
  if (lighting.use_scene_lights)
    for (const Light& l : scene_lights) add(l);
  for (const Light& l : lighting.extra_lights) add(l);
  return out;
}

// sRGB 8-bit -> linear, as a table (the kernel evaluates srgb_to_linear on the unorm value).
const std::array<float, 256>& SrgbTable() {
  static const std::array<float, 256> t = [] {
    std::array<float, 256> a{};
    for (int i = 0; i < 256; ++i) a[i] = shared::f32::srgb_to_linear(float(i) / 255.f);
    return a;
  }();
  return t;
}

// Level 0 is the texture; each next level halves (floor, at least 1) with a 2x2 box in linear RGB
// (the last row / column repeats for odd sizes), re-encoded to sRGB 8-bit.
void AppendMips(const Texture& tex, Flat& f, std::vector<Texel>& level_entries) {
  const Image& im = tex.image;
  if (im.type != PixelType::U8 || im.channels < 3)
    throw std::invalid_argument("render: texture '" + tex.name + "' must be 8-bit RGB or RGBA (is " +
                                std::string(PixelTypeName(im.type)) + " x" + std::to_string(im.channels) + ")");
  const auto& lut = SrgbTable();
  int w = im.width, h = im.height;
  std::vector<uint32_t> level(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint32_t p = 0;
      for (int k = 0; k < 3; ++k) p |= uint32_t(im.at<uint8_t>(x, y, k)) << (8 * k);
      p |= uint32_t(im.channels == 4 ? im.at<uint8_t>(x, y, 3) : 255) << 24;
      level[size_t(y) * w + x] = p;
    }
  std::vector<Texel> levels;
  for (;;) {
    levels.push_back({uint32_t(f.texels.size()), uint32_t(w), uint32_t(h), 0u});
    f.texels.insert(f.texels.end(), level.begin(), level.end());
    if (w == 1 && h == 1) break;
    const int nw = std::max(1, w / 2), nh = std::max(1, h / 2);
    std::vector<uint32_t> next(size_t(nw) * nh);
    for (int y = 0; y < nh; ++y)
      for (int x = 0; x < nw; ++x) {
        float acc[4] = {0, 0, 0, 0};
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const uint32_t p = level[size_t(std::min(2 * y + dy, h - 1)) * w + std::min(2 * x + dx, w - 1)];
            for (int k = 0; k < 3; ++k) acc[k] += lut[(p >> (8 * k)) & 0xffu];
            acc[3] += float(p >> 24) / 255.f;
          }
        uint32_t q = 0;
        for (int k = 0; k < 3; ++k)
          q |= uint32_t(std::lround(shared::f32::linear_to_srgb(acc[k] * 0.25f) * 255.f)) << (8 * k);
        q |= uint32_t(std::lround(std::clamp(acc[3] * 0.25f, 0.f, 1.f) * 255.f)) << 24;
        next[size_t(y) * nw + x] = q;
      }
    level.swap(next);
    w = nw, h = nh;
  }
  // Texture entries come first in tex_info, the level entries after all of them (Flatten).
  f.tex_info.push_back({uint32_t(level_entries.size()), uint32_t(levels.size()), levels[0][1], levels[0][2]});
  level_entries.insert(level_entries.end(), levels.begin(), levels.end());
}

Flat Flatten(const Scene& scene, const Bvh& bvh) {
  const Mesh& m = scene.mesh;
  const size_t nv = m.vertex_count(), nt = m.triangle_count();
  auto bad = [](const std::string& s) { throw std::invalid_argument("render: " + s); };
  if (nt == 0) bad("the scene has no triangles");
  if (bvh.triangles.size() != nt) bad("the BVH has " + std::to_string(bvh.triangles.size()) + " triangles, the mesh " + std::to_string(nt) + " (build it from scene.mesh)");
  if (scene.materials.empty()) bad("the scene has no material");
  if (scene.triangle_material.size() != nt) bad("triangle_material has " + std::to_string(scene.triangle_material.size()) + " entries for " + std::to_string(nt) + " triangles");
  if (!m.normals.empty() && m.normals.size() != nv) bad("normals count differs from the vertex count");
  if (!m.uvs.empty() && m.uvs.size() != nv) bad("uvs count differs from the vertex count");
  if (!m.colors.empty() && m.colors.size() != nv) bad("colors count differs from the vertex count");
  Flat f;
  f.has_normals = !m.normals.empty();
  f.verts.resize(2 * nv);
  for (size_t i = 0; i < nv; ++i) {
    const Eigen::Vector3f n = f.has_normals ? Eigen::Vector3f(m.normals[i].normalized()) : Eigen::Vector3f::Zero();
    const Eigen::Vector2f uv = m.uvs.empty() ? Eigen::Vector2f::Zero() : m.uvs[i];
    const uint32_t c = m.colors.empty() ? 0xffffffffu : PackUnorm4(m.colors[i]);
    f.verts[2 * i] = {Bits(n.allFinite() ? n.x() : 0.f), Bits(n.allFinite() ? n.y() : 0.f), Bits(n.allFinite() ? n.z() : 0.f), Bits(uv.x())};
    f.verts[2 * i + 1] = {Bits(uv.y()), c, 0u, 0u};
  }
  f.tris.resize(2 * nt);
  for (size_t t = 0; t < nt; ++t) {
    const auto& tri = m.triangles[t];
    const uint32_t mat = scene.triangle_material[t];
    if (mat >= scene.materials.size()) bad("triangle " + std::to_string(t) + " has material " + std::to_string(mat) + " of " + std::to_string(scene.materials.size()));
    for (uint32_t v : tri)
      if (v >= nv) bad("triangle " + std::to_string(t) + " indexes vertex " + std::to_string(v) + " of " + std::to_string(nv));
    const Eigen::Vector3f a = m.positions[tri[0]], b = m.positions[tri[1]], c = m.positions[tri[2]];
    const Eigen::Vector3f cr = (b - a).cross(c - a);
    const float world_area = cr.norm();
    const Eigen::Vector3f n = world_area > 0 ? Eigen::Vector3f(cr / world_area) : Eigen::Vector3f::UnitZ();
    float lod_base = -64.f;  // no UVs: level 0
    if (!m.uvs.empty() && world_area > 0) {
      const Eigen::Vector2f ua = m.uvs[tri[0]], ub = m.uvs[tri[1]], uc = m.uvs[tri[2]];
      const float uv_area = std::abs((ub - ua).x() * (uc - ua).y() - (ub - ua).y() * (uc - ua).x());
      if (uv_area > 0) lod_base = std::clamp(0.5f * std::log2(uv_area / world_area), -64.f, 64.f);
    }
    f.tris[2 * t] = {tri[0], tri[1], tri[2], mat};
    f.tris[2 * t + 1] = {Bits(n.x()), Bits(n.y()), Bits(n.z()), Bits(lod_base)};
  }
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& mt = scene.materials[i];
    if (mt.base_color_texture >= int(scene.textures.size()))
      bad("material " + std::to_string(i) + " ('" + mt.name + "') uses texture " + std::to_string(mt.base_color_texture) + " of " + std::to_string(scene.textures.size()));
    const Eigen::Vector4f bc = mt.base_color;
    f.materials.push_back({Bits(bc[0]), Bits(bc[1]), Bits(bc[2]), Bits(bc[3])});
    f.materials.push_back({Bits(mt.emissive.x()), Bits(mt.emissive.y()), Bits(mt.emissive.z()),
                           mt.base_color_texture < 0 ? kNone : uint32_t(mt.base_color_texture)});
  }
  std::vector<Texel> level_entries;
  for (const Texture& t : scene.textures) AppendMips(t, f, level_entries);
  f.texture_count = uint32_t(f.tex_info.size());
  for (Texel& t : f.tex_info) t[0] += f.texture_count;
  f.tex_info.insert(f.tex_info.end(), level_entries.begin(), level_entries.end());
  for (size_t i = 0; i < scene.lights.size(); ++i) CheckLight(scene.lights[i], "render: scene light " + std::to_string(i));
  return f;
}

// ---- the CPU reference: the kernel's per-pixel code, in C++ -------------------------------------

struct V3 {
  float x, y, z;
};

struct Shader {
  const Flat& f;
  const Bvh& bvh;
  const std::vector<Texel>& lights;
  const RenderOptions& o;

  Eigen::Vector3f TexelLinear(uint32_t off, uint32_t w, int x, int y) const {
    const uint32_t p = f.texels[off + uint32_t(y) * w + uint32_t(x)];
    return {shared::f32::srgb_to_linear(Unorm(p, 0)), shared::f32::srgb_to_linear(Unorm(p, 1)),
            shared::f32::srgb_to_linear(Unorm(p, 2))};
  }
  // Bilinear, REPEAT, of one level entry; uv's (0, 0) is the image's top-left corner (glTF).
  Eigen::Vector3f Bilinear(const Texel& level, float u, float v) const {
    const uint32_t off = level[0];
    const int w = int(level[1]), h = int(level[2]);
    const float x = u * float(w) - 0.5f, y = v * float(h) - 0.5f;
    const float fx0 = std::floor(x), fy0 = std::floor(y);
    const float ax = x - fx0, ay = y - fy0;
    auto wrap = [](float i, int n) {
      const int m = int(std::fmod(i, float(n)));
      return m < 0 ? m + n : m;
    };
    const int x0 = wrap(fx0, w), y0 = wrap(fy0, h);
    const int x1 = x0 + 1 == w ? 0 : x0 + 1, y1 = y0 + 1 == h ? 0 : y0 + 1;
    const Eigen::Vector3f top = TexelLinear(off, w, x0, y0) * (1.f - ax) + TexelLinear(off, w, x1, y0) * ax;
    const Eigen::Vector3f bot = TexelLinear(off, w, x0, y1) * (1.f - ax) + TexelLinear(off, w, x1, y1) * ax;
    return top * (1.f - ay) + bot * ay;
  }
  Eigen::Vector3f Sample(uint32_t tex, float u, float v, float lod) const {
    const Texel& info = f.tex_info[tex];
    const float max_level = float(info[1] - 1);
    lod = o.mipmaps ? std::clamp(lod, 0.f, max_level) : 0.f;
    if (!(lod >= 0.f)) lod = 0.f;  // NaN
    const float l0 = std::floor(lod);
    const float a = lod - l0;
    const uint32_t i0 = info[0] + uint32_t(l0);
    const Eigen::Vector3f c0 = Bilinear(f.tex_info[i0], u, v);
    if (a <= 0.f) return c0;
    return c0 * (1.f - a) + Bilinear(f.tex_info[i0 + 1], u, v) * a;
  }
  bool Occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float t_max) const {
    return AnyHit(bvh, org, dir, 0.f, t_max);
  }

  // Linear radiance (before exposure) at the hit of ray (org, dir, spread) on mesh triangle `tri`.
  Eigen::Vector3f Shade(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float spread, float t, uint32_t tri,
                        float bu, float bv) const {
    // The BVH's barycentrics are of its stored vertex order, which is the mesh's (bvh.cpp keeps it).
    const Texel& t0 = f.tris[2 * tri];
    const Texel& t1 = f.tris[2 * tri + 1];
    const float bw = 1.f - bu - bv;
    Eigen::Vector3f ng(Float(t1[0]), Float(t1[1]), Float(t1[2]));
    if (ng.dot(dir) > 0.f) ng = -ng;
    const Texel* va[3] = {&f.verts[2 * t0[0]], &f.verts[2 * t0[1]], &f.verts[2 * t0[2]]};
    const Texel* vb[3] = {&f.verts[2 * t0[0] + 1], &f.verts[2 * t0[1] + 1], &f.verts[2 * t0[2] + 1]};
    const float bary[3] = {bw, bu, bv};
    Eigen::Vector3f ns = ng;
    if (f.has_normals) {
      Eigen::Vector3f s = Eigen::Vector3f::Zero();
      for (int k = 0; k < 3; ++k) s += bary[k] * Eigen::Vector3f(Float((*va[k])[0]), Float((*va[k])[1]), Float((*va[k])[2]));
      const float len = s.norm();
      if (len > 1e-12f) {
        ns = s / len;
        if (ns.dot(ng) < 0.f) ns = -ns;
      }
    }
    float u = 0.f, v = 0.f;
    Eigen::Vector4f vcol = Eigen::Vector4f::Zero();
    for (int k = 0; k < 3; ++k) {
      u += bary[k] * Float((*va[k])[3]);
      v += bary[k] * Float((*vb[k])[0]);
      for (int c = 0; c < 4; ++c) vcol[c] += bary[k] * Unorm((*vb[k])[1], c);
    }
    const Texel& m0 = f.materials[2 * t0[3]];
    const Texel& m1 = f.materials[2 * t0[3] + 1];
    Eigen::Vector3f albedo(Float(m0[0]) * vcol[0], Float(m0[1]) * vcol[1], Float(m0[2]) * vcol[2]);
    if (m1[3] != kNone) {
      const Texel& info = f.tex_info[m1[3]];
      const float lod = shared::f32::cone_lod(Float(t1[3]), float(info[2]), float(info[3]), spread, t, std::abs(ng.dot(dir)));
      albedo = albedo.cwiseProduct(Sample(m1[3], u, v, lod));
    }
    const Eigen::Vector3f p = org + t * dir;
    const float eps = shared::f32::shadow_offset({p.x(), p.y(), p.z()}, t);
    const Eigen::Vector3f p_off = p + eps * ng;
    Eigen::Vector3f irr = o.lighting.ambient;
    auto vec = [](const Texel& t) { return shared::f32::real3(Float(t[0]), Float(t[1]), Float(t[2])); };
    auto eig = [](shared::f32::real3 v) { return Eigen::Vector3f(v.x, v.y, v.z); };
    for (size_t i = 0; i + RENDER_LIGHT_TEXELS <= lights.size(); i += RENDER_LIGHT_TEXELS) {
      const Texel& l0 = lights[i];
      const Eigen::Vector3f e = eig(vec(lights[i + 1]));
      const shared::f32::real3 q = vec(lights[i + 2]), axis = vec(lights[i + 3]);
      const uint32_t kind = l0[0];
      const int n = kind == RENDER_LIGHT_AREA ? int(l0[3]) : 1;
      for (int k = 0; k < n * n; ++k) {
        Eigen::Vector3f l, target = eig(q);
        float scale = 1.f;
        if (kind == RENDER_LIGHT_DIRECTIONAL) {
          l = -eig(q);
        } else {
          target = eig(kind == RENDER_LIGHT_AREA ? shared::f32::area_sample_point(q, vec(lights[i + 4]), vec(lights[i + 5]), n, k) : q);
          const Eigen::Vector3f d = target - p;
          const float dist = d.norm();
          if (!(dist > 0.f)) continue;
          l = d / dist;
          const shared::f32::real3 l3(l.x(), l.y(), l.z());
          if (kind == RENDER_LIGHT_AREA) {
            scale = shared::f32::area_sample_factor(axis, l3, dist);
          } else {
            scale = shared::f32::point_falloff(dist, Float(l0[2]));
            if (kind == RENDER_LIGHT_SPOT)
              scale *= shared::f32::spot_attenuation(-dot(axis, l3), Float(lights[i + 1][3]), Float(lights[i + 2][3]));
          }
        }
        if (ng.dot(l) <= 0.f) continue;  // the light is behind the surface
        const float c = ns.dot(l);
        if (c <= 0.f || scale <= 0.f) continue;
        if (o.lighting.shadows && l0[1] != 0u) {
          const float t_max = kind == RENDER_LIGHT_DIRECTIONAL ? INFINITY : (target - p_off).norm() * (1.f - 1e-5f);
          if (Occluded(p_off, l, t_max)) continue;
        }
        irr += e * (c * scale);
      }
    }
    return Eigen::Vector3f(Float(m1[0]), Float(m1[1]), Float(m1[2])) + albedo.cwiseProduct(irr);
  }
};

}  // namespace render_detail

RenderResult RenderCpu(const Scene& scene, const Bvh& bvh, const RenderJob& job, const RenderOptions& o) {
  using namespace render_detail;
  o.Check();
  const Flat f = Flatten(scene, bvh);
  const std::vector<Texel> lights = FlattenLights(scene.lights, o.lighting);
  const Shader shader{f, bvh, lights, o};
  const Camera& cam = job.camera;
  const int w = cam.width(), h = cam.height();
  RenderResult r;
  r.rgb = Image(w, h, 3, PixelType::U8);
  r.mask = Image(w, h, 1, PixelType::U8);
  if (o.want_depth) r.depth = Image(w, h, 1, PixelType::F32);
  const Eigen::Isometry3d world_from_cam = job.cam_from_world.inverse();
  const Eigen::Matrix3f rot = world_from_cam.linear().cast<float>();
  const Eigen::Vector3f center = world_from_cam.translation().cast<float>();
  const shared::f32::CameraParams cp = cam.gpu_params();
  const int tone = int(o.lighting.tone);
  std::array<uint8_t, 3> bg;
  for (int k = 0; k < 3; ++k) bg[k] = uint8_t(std::lround(o.background[k] * 255.f));
  // The camera's model is chosen once per image: the loop is compiled for each model.
  shared::f32::cam_visit(cam.model_id(), [&](auto model) {
    using Model = decltype(model);
    auto unproject = [&](float x, float y, Eigen::Vector3f& ray) {
      shared::f32::real3 r3;
      if (!Model::unproject(cp, {x, y}, r3)) return false;
      ray = {r3.x, r3.y, r3.z};
      return true;
    };
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        for (int k = 0; k < 3; ++k) r.rgb.at<uint8_t>(x, y, k) = bg[k];
        const float px = float(x) + 0.5f, py = float(y) + 0.5f;
        Eigen::Vector3f ray;
        if (!unproject(px, py, ray)) continue;
        // The ray exactly as RaycastCpu / raycast.comp form it (row . ray, in float).
        const Eigen::Vector3f dir(rot(0, 0) * ray.x() + rot(0, 1) * ray.y() + rot(0, 2) * ray.z(),
                                  rot(1, 0) * ray.x() + rot(1, 1) * ray.y() + rot(1, 2) * ray.z(),
                                  rot(2, 0) * ray.x() + rot(2, 1) * ray.y() + rot(2, 2) * ray.z());
        const std::optional<RayHit> hit = Intersect(bvh, center, dir);
        if (!hit) continue;
        // Spread angle: the chord to the neighbouring pixel centres' rays (camera frame), the larger.
        float spread = 0.f;
        Eigen::Vector3f nb;
        if (unproject(px + 1.f, py, nb) || unproject(px - 1.f, py, nb)) spread = std::max(spread, (nb - ray).norm());
        if (unproject(px, py + 1.f, nb) || unproject(px, py - 1.f, nb)) spread = std::max(spread, (nb - ray).norm());
        const Eigen::Vector3f rad = shader.Shade(center, dir, spread, hit->t, hit->triangle, hit->u, hit->v);
        for (int k = 0; k < 3; ++k) {
          const float d = shared::f32::linear_to_srgb(shared::f32::tone_map(tone, o.lighting.exposure * rad[k]));
          r.rgb.at<uint8_t>(x, y, k) = uint8_t(std::lround(d * 255.f));
        }
        r.mask.at<uint8_t>(x, y, 0) = 255;
        if (o.want_depth) r.depth.at<float>(x, y, 0) = o.depth_kind == DepthKind::Z ? hit->t * ray.z() : hit->t;
      }
    }
  });
  return r;
}

// ---- GPU ---------------------------------------------------------------------------------------

using GpuRenderParams = shared::f32::RenderParams;
static_assert(sizeof(GpuRenderParams) == 176);
static_assert(offsetof(GpuRenderParams, r00) == 64);
static_assert(offsetof(GpuRenderParams, ambient_r) == 112);
static_assert(offsetof(GpuRenderParams, light_count) == 140);
static_assert(offsetof(GpuRenderParams, depth_z) == 160);
static_assert(offsetof(GpuRenderParams, tile_row_stride) == 164);

namespace {
constexpr uint32_t kFirstBvhBinding = 7;  // render.comp's BVH_BINDING
constexpr uint32_t kOutRgba = kFirstBvhBinding + BVH_BINDING_COUNT, kOutDepth = kOutRgba + 1;

GpuRenderParams MakeParams(const RenderJob& job, const RenderOptions& o, uint32_t light_count, bool has_normals) {
  GpuRenderParams p{};
  p.cam = job.camera.gpu_params();
  const Eigen::Isometry3d w = job.cam_from_world.inverse();
  const Eigen::Matrix3f r = w.linear().cast<float>();
  const Eigen::Vector3f c = w.translation().cast<float>();
  p.r00 = r(0, 0), p.r01 = r(0, 1), p.r02 = r(0, 2), p.cx = c.x();
  p.r10 = r(1, 0), p.r11 = r(1, 1), p.r12 = r(1, 2), p.cy = c.y();
  p.r20 = r(2, 0), p.r21 = r(2, 1), p.r22 = r(2, 2), p.cz = c.z();
  p.ambient_r = o.lighting.ambient.x(), p.ambient_g = o.lighting.ambient.y(), p.ambient_b = o.lighting.ambient.z();
  p.exposure = o.lighting.exposure;
  p.bg_r = o.background.x(), p.bg_g = o.background.y(), p.bg_b = o.background.z();
  p.light_count = light_count;
  p.tone = uint32_t(o.lighting.tone);
  p.shadows = o.lighting.shadows ? 1u : 0u;
  p.mipmaps = o.mipmaps ? 1u : 0u;
  p.has_normals = has_normals ? 1u : 0u;
  p.depth_z = o.depth_kind == DepthKind::Z ? 1u : 0u;
  p.tile_row_stride = gpu::SpreadStride(gpu::DivUp(job.camera.height(), RENDER_TILE_Y));
  return p;
}
}  // namespace

struct Renderer::SceneData::State {
  BvhScene bvh;
  std::vector<gpu::Buffer> buffers;  // tris, verts, materials, tex_info, texels
  std::vector<gpu::BufferView> views;
  std::vector<Light> lights;          // the scene's, flattened per Run with the options' extras
  bool has_normals = false;
  uint64_t bytes = 0;
};
Renderer::SceneData::SceneData() = default;
Renderer::SceneData::~SceneData() = default;
Renderer::SceneData::SceneData(SceneData&&) noexcept = default;
Renderer::SceneData& Renderer::SceneData::operator=(SceneData&&) noexcept = default;
uint64_t Renderer::SceneData::device_bytes() const { return state_ ? state_->bytes + state_->bvh.device_bytes() : 0; }

struct Renderer::Impl {
  gpu::Context& ctx;
  RendererOptions options;
  std::map<std::vector<uint32_t>, gpu::ComputePipeline> pipelines;

  const gpu::ComputePipeline& Pipeline(int model, bool fov, const BvhScene& bvh) {
    std::vector<std::pair<uint32_t, uint32_t>> spec = {{0, uint32_t(model)}, {1, fov ? 1u : 0u}};
    bvh.AppendSpecialization(spec);
    std::vector<uint32_t> key;
    for (const auto& [id, v] : spec) key.push_back(id), key.push_back(v);
    auto it = pipelines.find(key);
    if (it != pipelines.end()) return it->second;
    gpu::ComputePipelineDesc desc{
        .spirv = gpu::FindShader("render"),
        .uniform_buffers = 1,                      // 0: RenderParams
        .texel_buffers = 6 + BVH_BINDING_COUNT,    // 1..6 scene arrays, 7.. the BVH
        .storage_texel_buffers = 2,                // rgba, depth
        .push_constant_bytes = 0,
        .specialization = spec,
        .name = "render",
    };
    return pipelines.emplace(key, gpu::ComputePipeline(ctx, desc)).first->second;
  }
};

Renderer::Renderer(gpu::Context& context, const RendererOptions& options)
    : impl_(std::make_unique<Impl>(Impl{context, options, {}})) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

Renderer::SceneData Renderer::Upload(const Scene& scene, const Bvh& bvh) {
  using namespace render_detail;
  gpu::Context& ctx = impl_->ctx;
  Flat f = Flatten(scene, bvh);
  auto state = std::make_unique<SceneData::State>();
  state->bvh = BvhScene(ctx, bvh);
  state->lights = scene.lights;
  state->has_normals = f.has_normals;
  if (f.tex_info.empty()) f.tex_info.push_back({0, 0, 0, 0});  // bindings need a buffer
  if (f.texels.empty()) f.texels.push_back(0);
  auto upload = [&](std::span<const std::byte> bytes, VkFormat format, uint32_t texel_bytes, uint64_t texels,
                    const char* what) {
    gpu::RequireTexelBufferElements(ctx, texels, std::string("render: the scene's ") + what);
    state->buffers.emplace_back(ctx, gpu::BufferDesc{.size = bytes.size(),
                                                     .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                                                     .memory = gpu::MemoryUsage::DeviceLocal,
                                                     .name = std::string("render ") + what});
    gpu::UploadToBuffer(ctx, state->buffers.back(), bytes);
    state->views.emplace_back(ctx, state->buffers.back(), format, texel_bytes);
    state->bytes += bytes.size();
  };
  state->buffers.reserve(5);
  state->views.reserve(5);
  auto texels16 = [&](const std::vector<Texel>& v, const char* what) {
    upload(std::as_bytes(std::span(v)), VK_FORMAT_R32G32B32A32_UINT, 16, v.size(), what);
  };
  texels16(f.tris, "triangles");
  texels16(f.verts, "vertices");
  texels16(f.materials, "materials");
  texels16(f.tex_info, "texture table");
  upload(std::as_bytes(std::span(f.texels)), VK_FORMAT_R8G8B8A8_UNORM, 4, f.texels.size(), "textures");
  SceneData s;
  s.state_ = std::move(state);
  return s;
}

std::vector<RenderResult> Renderer::Run(const SceneData& scene, std::span<const RenderJob> jobs, const RenderOptions& o) {
  using namespace render_detail;
  o.Check();
  if (!scene.state_) throw std::invalid_argument("render: the scene was not uploaded");
  gpu::Context& ctx = impl_->ctx;
  const SceneData::State& st = *scene.state_;
  std::vector<Texel> lights = FlattenLights(st.lights, o.lighting);
  const uint32_t light_count = uint32_t(lights.size() / RENDER_LIGHT_TEXELS);
  if (lights.empty()) lights.push_back({0, 0, 0, 0});
  gpu::Buffer light_buf(ctx, {.size = lights.size() * sizeof(Texel), .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                              .memory = gpu::MemoryUsage::DeviceLocal, .name = "render lights"});
  gpu::UploadToBuffer(ctx, light_buf, std::as_bytes(std::span(lights)));
  gpu::BufferView light_view(ctx, light_buf, VK_FORMAT_R32G32B32A32_UINT, 16);

  for (const RenderJob& j : jobs)
    gpu::RequireTexelBufferElements(ctx, uint64_t(j.camera.width()) * j.camera.height(),
                                    "render output " + std::to_string(j.camera.width()) + "x" +
                                        std::to_string(j.camera.height()));
  std::vector<GpuRenderParams> blocks;
  for (const RenderJob& j : jobs) blocks.push_back(MakeParams(j, o, light_count, st.has_normals));
  const gpu::UniformBlocks params = gpu::UploadUniformBlocks(ctx, std::span<const GpuRenderParams>(blocks), "render params");
  struct Out {
    gpu::OutputTexels rgba, depth;
    bool depth_in_place = false;
  };
  std::vector<Out> outs(jobs.size());
  // The depth maps are allocated first and written in place where the device can import their
  // memory (gpu::ImportOutputTexels, RendererOptions::import_host_memory): no download.
  const bool in_place = impl_->options.import_host_memory;
  std::vector<Image> depth(jobs.size());
  gpu::DescriptorArena arena(ctx, uint32_t(std::max<size_t>(jobs.size(), 1)));
  std::vector<gpu::PixelJob> dispatches;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Camera& cam = jobs[j].camera;
    const uint64_t px = uint64_t(cam.width()) * cam.height();
    outs[j].rgba = gpu::MakeOutputTexels(ctx, px, "render rgba " + std::to_string(j));
    if (o.want_depth) depth[j] = Image(cam.width(), cam.height(), 1, PixelType::F32);
    if (o.want_depth && in_place) {
      if (auto t = gpu::ImportOutputTexels(ctx, depth[j].data, px, "render depth " + std::to_string(j))) {
        outs[j].depth = std::move(*t);
        outs[j].depth_in_place = true;
      }
    }
    if (!outs[j].depth_in_place) outs[j].depth = gpu::MakeOutputTexels(ctx, px, "render depth " + std::to_string(j));
    const gpu::ComputePipeline& pipe = impl_->Pipeline(cam.model_id(), cam.fov_limit_deg().has_value(), st.bvh);
    gpu::DescriptorSet set = arena.Allocate(pipe);
    set.Bind(0, params.buffer, params.offset(j), sizeof(GpuRenderParams));
    for (uint32_t b = 0; b < 5; ++b) set.Bind(1 + b, st.views[b]);
    set.Bind(6, light_view);
    st.bvh.Bind(set, kFirstBvhBinding);
    set.Bind(kOutRgba, outs[j].rgba.view);
    set.Bind(kOutDepth, outs[j].depth.view);
    dispatches.push_back({&pipe, set, uint32_t(cam.width()), uint32_t(cam.height())});
  }
  ctx.Submit([&](VkCommandBuffer cmd) { gpu::DispatchPixelJobs(cmd, dispatches, RENDER_TILE_X, RENDER_TILE_Y); });
  std::vector<RenderResult> results;
  results.reserve(jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Camera& cam = jobs[j].camera;
    const size_t px = size_t(cam.width()) * cam.height();
    // The packed RGBA words, read where they are when the buffer is mapped (lavapipe, integrated
    // GPUs), else downloaded.
    std::vector<uint32_t> downloaded;
    const uint32_t* rgba = nullptr;
    if (in_place && outs[j].rgba.buffer.mapped() != nullptr) {
      outs[j].rgba.buffer.invalidate();
      rgba = static_cast<const uint32_t*>(outs[j].rgba.buffer.mapped());
    } else {
      downloaded.resize(px);
      gpu::DownloadFromBuffer(ctx, outs[j].rgba.buffer, std::as_writable_bytes(std::span(downloaded)));
      rgba = downloaded.data();
    }
    RenderResult r;
    r.rgb = Image(cam.width(), cam.height(), 3, PixelType::U8);
    r.mask = Image(cam.width(), cam.height(), 1, PixelType::U8);
    uint8_t* rgb = r.rgb.ptr<uint8_t>();
    uint8_t* mask = r.mask.ptr<uint8_t>();
    for (size_t i = 0; i < px; ++i) {
      for (int k = 0; k < 3; ++k) rgb[3 * i + size_t(k)] = uint8_t(rgba[i] >> (8 * k));
      mask[i] = uint8_t(rgba[i] >> 24);
    }
    if (o.want_depth) {
      r.depth = std::move(depth[j]);
      if (!outs[j].depth_in_place) gpu::DownloadFromBuffer(ctx, outs[j].depth.buffer, r.depth.data);
    }
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace vircam
