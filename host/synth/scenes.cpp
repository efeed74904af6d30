#include "host/synth/scenes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "host/synth/textures.h"

namespace vircam::synth {
namespace {

using V3 = Eigen::Vector3f;

// Adds geometry and materials to a Scene. Faces are given by a centre, a half-extent `right` and a
// half-extent `up` vector; their front (normal right x up) faces the viewer. Texture coordinates
// are in metres / `tile` (a texture cell every `tile` metres, see Face) or, with tile <= 0, 0..1 across
// the face (posters, signs): glTF's uv (0, 0) is the image's top-left corner.
class Builder {
 public:
  Builder(Scene& scene, uint64_t seed) : s_(scene), seed_(MixSeed(seed, 0xce11)) {}

  uint32_t Material(const std::string& name, Image texture, const V3& color = V3::Ones(),
                    const V3& emissive = V3::Zero()) {
    vircam::Material m;
    m.name = name;
    m.base_color = Eigen::Vector4f(color.x(), color.y(), color.z(), 1.f);
    m.emissive = emissive;
    if (!texture.empty()) {
      m.base_color_texture = int(s_.textures.size());
      s_.textures.push_back(Texture{name + ".png", std::move(texture)});
    }
    s_.materials.push_back(std::move(m));
    return uint32_t(s_.materials.size() - 1);
  }

  // exact_repeat: every cell's copy unchanged, for a scene that is translation-symmetric on purpose
  // (MakePeriodicHall).
  void Face(const V3& c, const V3& right, const V3& up, uint32_t mat, float tile, bool exact_repeat = false) {
    const V3 n = right.cross(up).normalized();
    const V3 tl = c - right + up;  // the face's top-left corner
    if (tile <= 0) {               // posters, signs: the texture once across the face
      Quad(tl, right * 2, -up * 2, n, mat, {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}});
      return;
    }
    // Tiled faces: cut on the world-aligned grid of `tile` metres, so neighbouring faces line up,
    // and each cell's texture turned / mirrored / shifted by quarters, chosen by a hash of the cell.
    // A texture repeated unchanged would make the scene exactly translation-symmetric (a floor
    // shifted by a multiple of the tile looks the same from every viewpoint), and localization
    // then finds poses off by whole tiles with many inliers; real floors and walls are not that
    // regular. Horizontal faces (floors, ceilings) turn by any quarter; walls keep their up.
    const V3 ru = right.normalized(), dv = -up.normalized();
    const float w = 2 * right.norm(), h = 2 * up.norm();
    const float u0 = Offset(tl, ru) / tile, v0 = tl.dot(dv) / tile;  // grid coordinates of the corner
    const bool horizontal = std::abs(n.y()) > 0.5f;
    const float u1 = u0 + w / tile, v1 = v0 + h / tile;
    for (float cv = std::floor(v0); cv < v1 - 1e-4f; cv += 1) {
      for (float cu = std::floor(u0); cu < u1 - 1e-4f; cu += 1) {
        const float a0 = std::max(u0, cu), a1 = std::min(u1, cu + 1);
        const float b0 = std::max(v0, cv), b1 = std::min(v1, cv + 1);
        if (a1 - a0 < 1e-4f || b1 - b0 < 1e-4f) continue;
        // The cell's key: its grid index, the plane it lies in and the material.
        const float plane = horizontal ? tl.y() : n.x() * tl.x() + n.z() * tl.z();
        uint64_t key = MixSeed(seed_, mat);
        for (float k : {cu, cv, std::round(plane * 100.f), std::round(n.x() * 2 + n.y() * 4 + n.z() * 8)})
          key = MixSeed(key, uint64_t(int64_t(k)));
        if (exact_repeat) key = 0;  // no turn, no mirror, no shift
        const uint32_t turn = horizontal ? uint32_t(key & 3) : 0, mirror = uint32_t(key >> 2) & 1;
        const Eigen::Vector2f shift(float((key >> 3) & 3) / 4, float((key >> 5) & 3) / 4);
        auto uv = [&](float a, float b) {  // cell-local (0..1) -> texture coordinates
          Eigen::Vector2f f(a - cu, b - cv);
          if (mirror) f.x() = 1 - f.x();
          for (uint32_t t = 0; t < turn; ++t) f = Eigen::Vector2f(1 - f.y(), f.x());
          return Eigen::Vector2f(f + shift);
        };
        const V3 p0 = tl + ru * ((a0 - u0) * tile) + dv * ((b0 - v0) * tile);
        Quad(p0, ru * ((a1 - a0) * tile), dv * ((b1 - b0) * tile), n, mat,
             {{uv(a0, b0), uv(a1, b0), uv(a1, b1), uv(a0, b1)}});
      }
    }
  }

  // A face with outward normal n (axis-aligned), centred at c, half sizes along its two axes.
  void AxisFace(const V3& c, const V3& n, float half_w, float half_h, uint32_t mat, float tile,
                bool exact_repeat = false) {
    V3 up = std::abs(n.y()) > 0.5f ? V3(0, 0, n.y() > 0 ? -1.f : 1.f) : V3(0, 1, 0);
    const V3 right = up.cross(n).normalized();
    Face(c, right * half_w, up * half_h, mat, tile, exact_repeat);
  }

  // The six outward faces of the box [lo, hi] (skipping the bottom if `bottom` is false).
  void Box(const V3& lo, const V3& hi, uint32_t mat, float tile, bool bottom = true) {
    const V3 c = (lo + hi) / 2, h = (hi - lo) / 2;
    AxisFace(c + V3(h.x(), 0, 0), V3(1, 0, 0), h.z(), h.y(), mat, tile);
    AxisFace(c - V3(h.x(), 0, 0), V3(-1, 0, 0), h.z(), h.y(), mat, tile);
    AxisFace(c + V3(0, 0, h.z()), V3(0, 0, 1), h.x(), h.y(), mat, tile);
    AxisFace(c - V3(0, 0, h.z()), V3(0, 0, -1), h.x(), h.y(), mat, tile);
    AxisFace(c + V3(0, h.y(), 0), V3(0, 1, 0), h.x(), h.z(), mat, tile);
    if (bottom) AxisFace(c - V3(0, h.y(), 0), V3(0, -1, 0), h.x(), h.z(), mat, tile);
  }

  // An open vertical cylinder (side only) around (x, z) from y0 to y1, and its top cap.
  void Cylinder(float x, float z, float radius, float y0, float y1, int segments, uint32_t mat, float tile,
                bool cap = true) {
    const uint32_t base = uint32_t(s_.mesh.positions.size());
    const float circumference = float(2 * M_PI) * radius;
    for (int i = 0; i <= segments; ++i) {
      const float a = float(2 * M_PI) * float(i) / float(segments);
      const V3 n(std::sin(a), 0, std::cos(a));
      for (float y : {y1, y0}) {
        s_.mesh.positions.push_back(V3(x, y, z) + radius * n);
        s_.mesh.normals.push_back(n);
        s_.mesh.uvs.push_back({circumference * float(i) / float(segments) / tile, -y / tile});
      }
    }
    for (int i = 0; i < segments; ++i) {
      const uint32_t t0 = base + 2 * uint32_t(i), b0 = t0 + 1, t1 = t0 + 2, b1 = t0 + 3;
      s_.mesh.triangles.push_back({t0, b0, b1});
      s_.mesh.triangles.push_back({t0, b1, t1});
      s_.triangle_material.push_back(mat);
      s_.triangle_material.push_back(mat);
    }
    if (!cap) return;
    const uint32_t centre = uint32_t(s_.mesh.positions.size());
    s_.mesh.positions.push_back(V3(x, y1, z));
    s_.mesh.normals.push_back(V3(0, 1, 0));
    s_.mesh.uvs.push_back({x / tile, z / tile});
    for (int i = 0; i <= segments; ++i) {
      const float a = float(2 * M_PI) * float(i) / float(segments);
      const V3 p = V3(x, y1, z) + radius * V3(std::sin(a), 0, std::cos(a));
      s_.mesh.positions.push_back(p);
      s_.mesh.normals.push_back(V3(0, 1, 0));
      s_.mesh.uvs.push_back({p.x() / tile, p.z() / tile});
    }
    for (int i = 0; i < segments; ++i) {
      s_.mesh.triangles.push_back({centre, centre + 1 + uint32_t(i), centre + 2 + uint32_t(i)});
      s_.triangle_material.push_back(mat);
    }
  }

 private:
  // A quad from corner p0 spanning `right` and `down` (front = right x -down), texture coordinates
  // at its TL TR BR BL corners.
  void Quad(const V3& p0, const V3& right, const V3& down, const V3& n, uint32_t mat,
            const std::array<Eigen::Vector2f, 4>& uv) {
    const V3 p[4] = {p0, p0 + right, p0 + right + down, p0 + down};
    const uint32_t base = uint32_t(s_.mesh.positions.size());
    for (int i = 0; i < 4; ++i) {
      s_.mesh.positions.push_back(p[i]);
      s_.mesh.normals.push_back(n);
      s_.mesh.uvs.push_back(uv[i]);
    }
    s_.mesh.triangles.push_back({base, base + 3, base + 2});
    s_.mesh.triangles.push_back({base, base + 2, base + 1});
    s_.triangle_material.push_back(mat);
    s_.triangle_material.push_back(mat);
  }
  // The horizontal coordinate of p along `right` (world-aligned texture offset).
  static float Offset(const V3& p, const V3& right) {
    const V3 r = right.normalized();
    return p.x() * r.x() + p.z() * r.z() + (std::abs(r.y()) > 0.5f ? p.y() * r.y() : 0.f);
  }
  Scene& s_;
  uint64_t seed_;  // for the cells' texture transforms
};

// Bay labels: a letter per side / row and a number per bay, plus a word that differs per seed.
std::string BayLabel(Rng& rng, char side, int bay) {
  static const char* kWords[] = {"GATE", "EXIT", "SHOP", "CAFE", "INFO", "HALL", "DOOR", "LIFT",
                                 "BOOK", "BANK", "DESK", "ROOM", "WING", "TRAM", "STOP", "PARK"};
  return std::string(kWords[rng.Int(16)]) + " " + side + std::to_string(bay + 1);
}

void AddLamp(Builder& b, SynthScene& out, uint32_t lamp_mat, const V3& centre, float intensity, float range) {
  b.Box(centre - V3(0.2f, 0.08f, 0.2f), centre + V3(0.2f, 0.08f, 0.2f), lamp_mat, 0.5f);
  Light l;
  l.kind = Light::Kind::Point;
  l.color = V3(1.0f, 0.82f, 0.6f);  // sodium-ish warm white
  l.intensity = intensity;
  l.position = centre - V3(0, 0.2f, 0);  // just below the lamp box, so shadow rays leave it
  l.range = range;
  out.night_lights.push_back(l);
  out.lamp_positions.push_back(centre);
}

Light Sun(float azimuth_deg, float elevation_deg, float intensity) {
  const float az = azimuth_deg * float(M_PI / 180), el = elevation_deg * float(M_PI / 180);
  Light l;
  l.kind = Light::Kind::Directional;
  l.color = V3(1.0f, 0.96f, 0.88f);
  l.intensity = intensity;
  l.direction = -V3(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));  // travels down
  return l;
}

// A wall face seen from inside (normal n), posters and signs along it at bay centres.
void PostersAndSigns(Builder& b, Rng& rng, uint64_t seed, const V3& wall_point, const V3& n,
                     const std::vector<float>& along, char side, float poster_y, float sign_y, uint64_t tag) {
  const V3 up(0, 1, 0);
  const V3 right = up.cross(n).normalized();
  for (size_t i = 0; i < along.size(); ++i) {
    const V3 c = wall_point + right * along[i] + n * 0.02f;
    const uint32_t poster = b.Material("poster_" + std::string(1, side) + std::to_string(i),
                                       PosterTexture(MixSeed(seed, tag + 2 * i), 256, 384));
    b.Face(c + V3(0, poster_y, 0), right * 0.6f, up * 0.9f, poster, 0);
    const std::string label = BayLabel(rng, side, int(i));
    const uint32_t sign = b.Material("sign_" + std::string(1, side) + std::to_string(i),
                                     SignTexture(MixSeed(seed, tag + 2 * i + 1), 384, 96, label));
    b.Face(c + V3(0, sign_y, 0) + n * 0.03f, right * 1.2f, up * 0.3f, sign, 0);
  }
}

}  // namespace

bool WalkableArea::Contains(const Vec2f& p, float clearance) const {
  bool inside = false;
  for (const Rect& r : regions)
    if (p.x() >= r.lo.x() + clearance && p.x() <= r.hi.x() - clearance && p.y() >= r.lo.y() + clearance &&
        p.y() <= r.hi.y() - clearance)
      inside = true;
  if (!inside) return false;
  for (const Rect& r : blocked_rects)
    if (p.x() > r.lo.x() - clearance && p.x() < r.hi.x() + clearance && p.y() > r.lo.y() - clearance &&
        p.y() < r.hi.y() + clearance)
      return false;
  for (const Disc& d : blocked_discs)
    if ((p - d.center).norm() < d.radius + clearance) return false;
  return true;
}

SynthScene MakeAtrium(uint64_t seed) {
  SynthScene out;
  out.name = "atrium";
  Builder b(out.scene, seed);
  Rng rng(MixSeed(seed, 100));
  const float C = 14.f, W = 19.f, kRoof = 6.2f, kTop = 12.f, kColumnTop = 5.5f, kSpacing = 3.5f;

  const uint32_t tiles = b.Material("courtyard_tiles", TileTexture(MixSeed(seed, 1), 512, 4, {0.75f, 0.68f, 0.55f},
                                                                    {0.35f, 0.38f, 0.42f}, {0.2f, 0.2f, 0.2f}));
  const uint32_t stone = b.Material("gallery_stone", NoiseTexture(MixSeed(seed, 2), 512, {0.35f, 0.33f, 0.3f},
                                                                   {0.8f, 0.76f, 0.7f}, 6, 6));
  const uint32_t brick = b.Material("facade_brick", BrickTexture(MixSeed(seed, 3), 512, 12, 5, {0.62f, 0.3f, 0.2f},
                                                                  {0.8f, 0.78f, 0.72f}));
  const uint32_t marble = b.Material("column_marble", MarbleTexture(MixSeed(seed, 4), 512, {0.86f, 0.84f, 0.8f},
                                                                     {0.25f, 0.25f, 0.3f}));
  const uint32_t wood = b.Material("gallery_ceiling", WoodTexture(MixSeed(seed, 5), 512, 8, {0.7f, 0.5f, 0.3f},
                                                                   {0.35f, 0.2f, 0.1f}));
  const uint32_t plaster = b.Material("architrave", NoiseTexture(MixSeed(seed, 6), 512, {0.55f, 0.5f, 0.42f},
                                                                  {0.92f, 0.9f, 0.84f}, 12, 5));
  const uint32_t green = b.Material("planter", NoiseTexture(MixSeed(seed, 7), 512, {0.08f, 0.25f, 0.05f},
                                                             {0.45f, 0.7f, 0.25f}, 24, 5));
  const uint32_t metal = b.Material("lamp_post", NoiseTexture(MixSeed(seed, 8), 256, {0.1f, 0.1f, 0.12f},
                                                               {0.4f, 0.4f, 0.45f}, 8, 4));
  const uint32_t lamp = b.Material("lamp", Image(), {1.f, 0.95f, 0.8f}, {4.f, 3.4f, 2.5f});

  // Floors: courtyard tiles, gallery stone (four strips).
  b.AxisFace({0, 0, 0}, {0, 1, 0}, C, C, tiles, 2.f);
  for (int s = -1; s <= 1; s += 2) {
    b.AxisFace({0, 0, s * (C + W) / 2}, {0, 1, 0}, W, (W - C) / 2, stone, 3.f);
    b.AxisFace({s * (C + W) / 2, 0, 0}, {0, 1, 0}, (W - C) / 2, C, stone, 3.f);
  }
  // Facades at |x|, |z| = W facing in, up to kTop; upper facades above the gallery roof at C.
  for (int s = -1; s <= 1; s += 2) {
    b.AxisFace({s * W, kTop / 2, 0}, {-float(s), 0, 0}, W, kTop / 2, brick, 3.f);
    b.AxisFace({0, kTop / 2, s * W}, {0, 0, -float(s)}, W, kTop / 2, brick, 3.f);
  }
  // Gallery ceiling (facing down) and roof top (facing up), an architrave over the columns.
  for (int s = -1; s <= 1; s += 2) {
    b.AxisFace({0, kRoof, s * (C + W) / 2}, {0, -1, 0}, W, (W - C) / 2, wood, 2.f);
    b.AxisFace({s * (C + W) / 2, kRoof, 0}, {0, -1, 0}, (W - C) / 2, C, wood, 2.f);
    b.AxisFace({0, kRoof + 0.4f, s * (C + W) / 2}, {0, 1, 0}, W, (W - C) / 2, stone, 3.f);
    b.AxisFace({s * (C + W) / 2, kRoof + 0.4f, 0}, {0, 1, 0}, (W - C) / 2, C, stone, 3.f);
    b.Box({-C - 0.5f, kColumnTop, s * C - 0.5f}, {C + 0.5f, kRoof + 0.4f, s * C + 0.5f}, plaster, 1.5f);
    b.Box({s * C - 0.5f, kColumnTop, -C + 0.5f}, {s * C + 0.5f, kRoof + 0.4f, C - 0.5f}, plaster, 1.5f);
  }
  // Columns every kSpacing along the courtyard's edge (the corners shared): 8 bays per side.
  const int bays = int(std::lround(2 * C / kSpacing));
  std::vector<Vec2f> columns;
  for (int i = 0; i < bays; ++i) {
    const float t = -C + kSpacing * float(i);
    columns.push_back({t, -C});
    columns.push_back({C, t});
    columns.push_back({-t, C});
    columns.push_back({-C, -t});
  }
  for (const Vec2f& c : columns) {
    b.Box({c.x() - 0.5f, 0, c.y() - 0.5f}, {c.x() + 0.5f, 0.4f, c.y() + 0.5f}, stone, 1.f, false);
    b.Cylinder(c.x(), c.y(), 0.35f, 0.4f, kColumnTop - 0.3f, 16, marble, 1.5f, false);
    b.Box({c.x() - 0.5f, kColumnTop - 0.3f, c.y() - 0.5f}, {c.x() + 0.5f, kColumnTop, c.y() + 0.5f}, plaster, 1.f);
    out.walkable.blocked_rects.push_back({{c.x() - 0.5f, c.y() - 0.5f}, {c.x() + 0.5f, c.y() + 0.5f}});
  }
  // Posters and signs on the gallery walls, one per bay, and a lamp per bay under the ceiling.
  std::vector<float> along;
  for (int i = 0; i < bays; ++i) along.push_back(-C + kSpacing * (float(i) + 0.5f));
  const char sides[4] = {'N', 'E', 'S', 'W'};
  const V3 wall_points[4] = {{0, 0, -W}, {W, 0, 0}, {0, 0, W}, {-W, 0, 0}};
  const V3 normals[4] = {{0, 0, 1}, {-1, 0, 0}, {0, 0, -1}, {1, 0, 0}};
  for (int k = 0; k < 4; ++k) {
    PostersAndSigns(b, rng, seed, wall_points[k], normals[k], along, sides[k], 1.9f, 3.4f, 1000 + 100 * uint64_t(k));
    const V3 right = V3(0, 1, 0).cross(normals[k]);
    for (float a : along) {
      const V3 mid = wall_points[k] + normals[k] * ((W - C) / 2) + right * a;
      AddLamp(b, out, lamp, {mid.x(), kRoof - 0.3f, mid.z()}, 30.f, 14.f);
    }
  }
  // The courtyard: a fountain at the centre, four planters and eight lamp posts on the axes.
  b.Cylinder(0, 0, 2.5f, 0, 0.6f, 40, marble, 1.5f);
  b.Cylinder(0, 0, 0.4f, 0.6f, 2.6f, 16, plaster, 1.f);
  b.Cylinder(0, 0, 0.9f, 2.6f, 2.8f, 24, marble, 1.f);
  out.walkable.blocked_discs.push_back({{0, 0}, 2.5f});
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sz = -1; sz <= 1; sz += 2) {
      const Vec2f p(7.f * float(sx), 7.f * float(sz));
      b.Box({p.x() - 1.2f, 0, p.y() - 1.2f}, {p.x() + 1.2f, 0.5f, p.y() + 1.2f}, stone, 1.f, false);
      b.Box({p.x() - 1.0f, 0.5f, p.y() - 1.0f}, {p.x() + 1.0f, 1.3f, p.y() + 1.0f}, green, 1.f, false);
      out.walkable.blocked_rects.push_back({p - Vec2f(1.2f, 1.2f), p + Vec2f(1.2f, 1.2f)});
    }
  for (int k = 0; k < 8; ++k) {
    const float a = float(M_PI / 4) * float(k);
    const Vec2f p = 9.5f * Vec2f(std::sin(a), std::cos(a)) / std::max(std::abs(std::sin(a)), std::abs(std::cos(a)));
    b.Cylinder(p.x(), p.y(), 0.08f, 0, 3.8f, 8, metal, 1.f);
    AddLamp(b, out, lamp, {p.x(), 3.9f, p.y()}, 40.f, 16.f);
    out.walkable.blocked_discs.push_back({p, 0.08f});
  }
  out.walkable.regions.push_back({{-W, -W}, {W, W}});
  const float r = 11.5f;
  out.route = {{-r, -r}, {r, -r}, {r, r}, {-r, r}};
  out.scene.lights.push_back(Sun(35.f, 52.f, 2.0f));
  out.day_ambient = V3(0.32f, 0.36f, 0.42f);
  return out;
}

SynthScene MakeConcourse(uint64_t seed) {
  SynthScene out;
  out.name = "concourse";
  Builder b(out.scene, seed);
  Rng rng(MixSeed(seed, 200));
  const float L = 40.f, Wd = 7.f, H = 7.f, kBay = 8.f, kSky = 2.f;
  const int bays = int(2 * L / kBay);

  const uint32_t tiles = b.Material("floor_tiles", TileTexture(MixSeed(seed, 11), 512, 5, {0.82f, 0.8f, 0.74f},
                                                                {0.3f, 0.32f, 0.36f}, {0.15f, 0.15f, 0.15f}));
  const uint32_t wall = b.Material("wall_brick", BrickTexture(MixSeed(seed, 12), 512, 14, 6, {0.5f, 0.45f, 0.42f},
                                                               {0.75f, 0.75f, 0.72f}));
  const uint32_t upper = b.Material("upper_wall", NoiseTexture(MixSeed(seed, 13), 512, {0.45f, 0.5f, 0.55f},
                                                                {0.85f, 0.87f, 0.9f}, 10, 6));
  const uint32_t ceiling = b.Material("ceiling_panels", WoodTexture(MixSeed(seed, 14), 512, 6, {0.75f, 0.72f, 0.65f},
                                                                     {0.4f, 0.38f, 0.34f}));
  const uint32_t pillar = b.Material("pillar_marble", MarbleTexture(MixSeed(seed, 15), 512, {0.55f, 0.6f, 0.62f},
                                                                     {0.1f, 0.12f, 0.15f}));
  const uint32_t beam = b.Material("beam", NoiseTexture(MixSeed(seed, 16), 256, {0.3f, 0.3f, 0.32f},
                                                         {0.65f, 0.65f, 0.68f}, 8, 5));
  const uint32_t bench = b.Material("bench_wood", WoodTexture(MixSeed(seed, 17), 256, 5, {0.6f, 0.4f, 0.2f},
                                                               {0.3f, 0.18f, 0.08f}));
  const uint32_t lamp = b.Material("lamp", Image(), {1.f, 0.95f, 0.8f}, {4.f, 3.4f, 2.5f});

  b.AxisFace({0, 0, 0}, {0, 1, 0}, Wd, L, tiles, 3.f);
  // Side walls (brick below 3 m, plaster above), end walls.
  for (int s = -1; s <= 1; s += 2) {
    b.AxisFace({s * Wd, 1.5f, 0}, {-float(s), 0, 0}, L, 1.5f, wall, 3.f);
    b.AxisFace({s * Wd, (H + 3) / 2, 0}, {-float(s), 0, 0}, L, (H - 3) / 2, upper, 4.f);
    b.AxisFace({0, H / 2, s * L}, {0, 0, -float(s)}, Wd, H / 2, upper, 4.f);
    // Ceiling on either side of the skylight strip, facing down; the roof above it, facing up.
    b.AxisFace({s * (Wd + kSky) / 2, H, 0}, {0, -1, 0}, (Wd - kSky) / 2, L, ceiling, 2.f);
    b.AxisFace({s * (Wd + kSky) / 2, H + 0.3f, 0}, {0, 1, 0}, (Wd - kSky) / 2, L, beam, 3.f);
  }
  // End walls: a big sign and two posters each.
  for (int s = -1; s <= 1; s += 2) {
    const V3 n(0, 0, -float(s));
    const uint32_t sign = b.Material(std::string("end_sign_") + (s < 0 ? "S" : "N"),
                                     SignTexture(MixSeed(seed, 300 + uint64_t(s + 1)), 512, 128,
                                                 s < 0 ? "TERMINAL " + std::to_string(1 + rng.Int(9)) : "PLATFORMS"));
    b.Face(V3(0, 4.5f, s * L) + n * 0.02f, V3(0, 1, 0).cross(n) * 3.f, V3(0, 0.75f, 0), sign, 0);
    PostersAndSigns(b, rng, seed, {0, 0, s * L}, n, {-4.f, 4.f}, s < 0 ? 'S' : 'N', 1.9f, 3.3f,
                    3000 + 100 * uint64_t(s + 1));
  }
  // Bays: pillars at |x| = 4.8 at the bay boundaries, beams across, lamps, shop fronts, benches.
  std::vector<float> centres;
  for (int i = 0; i < bays; ++i) centres.push_back(-L + kBay * (float(i) + 0.5f));
  for (int i = 0; i <= bays; ++i) {
    const float z = -L + kBay * float(i);
    if (i > 0 && i < bays)
      for (int s = -1; s <= 1; s += 2) {
        b.Box({s * 4.8f - 0.35f, 0, z - 0.35f}, {s * 4.8f + 0.35f, H, z + 0.35f}, pillar, 1.5f, false);
        out.walkable.blocked_rects.push_back({{s * 4.8f - 0.35f, z - 0.35f}, {s * 4.8f + 0.35f, z + 0.35f}});
      }
    b.Box({-Wd, H - 0.7f, z - 0.3f}, {Wd, H, z + 0.3f}, beam, 2.f);
  }
  for (int s = -1; s <= 1; s += 2) {
    const V3 n(-float(s), 0, 0);
    // Along the wall's own right axis: right = up x n, so positions are mirrored on one side.
    std::vector<float> along;
    for (float z : centres) along.push_back(V3(0, 1, 0).cross(n).z() * z);
    PostersAndSigns(b, rng, seed, {s * Wd, 0, 0}, n, along, s < 0 ? 'W' : 'E', 1.9f, 3.4f, 2000 + 100 * uint64_t(s + 1));
  }
  for (size_t i = 0; i < centres.size(); ++i) {
    for (int s = -1; s <= 1; s += 2) AddLamp(b, out, lamp, {s * 3.2f, H - 0.9f, centres[i]}, 30.f, 14.f);
    if (i % 2 == 1 && i + 1 < centres.size()) {
      b.Box({-0.35f, 0.42f, centres[i] - 1.5f}, {0.35f, 0.5f, centres[i] + 1.5f}, bench, 1.f);
      b.Box({-0.3f, 0, centres[i] - 1.3f}, {0.3f, 0.42f, centres[i] - 1.1f}, beam, 1.f, false);
      b.Box({-0.3f, 0, centres[i] + 1.1f}, {0.3f, 0.42f, centres[i] + 1.3f}, beam, 1.f, false);
      out.walkable.blocked_rects.push_back({{-0.35f, centres[i] - 1.5f}, {0.35f, centres[i] + 1.5f}});
    }
  }
  out.walkable.regions.push_back({{-Wd, -L}, {Wd, L}});
  out.route = {{-2.2f, -36.f}, {-2.2f, 36.f}, {2.2f, 36.f}, {2.2f, -36.f}};
  out.scene.lights.push_back(Sun(-20.f, 60.f, 2.0f));
  out.day_ambient = V3(0.3f, 0.32f, 0.36f);
  return out;
}

SynthScene MakeHall(uint64_t seed) {
  SynthScene out;
  out.name = "hall";
  Builder b(out.scene, seed);
  Rng rng(MixSeed(seed, 300));
  const float X = 21.f, Z = 15.f, H = 10.f;

  const uint32_t tiles = b.Material("floor_tiles", TileTexture(MixSeed(seed, 21), 512, 4, {0.55f, 0.45f, 0.35f},
                                                                {0.85f, 0.82f, 0.75f}, {0.25f, 0.22f, 0.2f}));
  const uint32_t panel = b.Material("wall_panels", WoodTexture(MixSeed(seed, 22), 512, 7, {0.55f, 0.38f, 0.22f},
                                                                {0.28f, 0.16f, 0.08f}));
  const uint32_t upper = b.Material("upper_wall", BrickTexture(MixSeed(seed, 23), 512, 10, 4, {0.72f, 0.68f, 0.6f},
                                                                {0.4f, 0.38f, 0.35f}));
  const uint32_t ceiling = b.Material("ceiling", NoiseTexture(MixSeed(seed, 24), 512, {0.4f, 0.42f, 0.45f},
                                                               {0.85f, 0.85f, 0.82f}, 8, 6));
  const uint32_t pillar = b.Material("pillar_marble", MarbleTexture(MixSeed(seed, 25), 512, {0.75f, 0.7f, 0.62f},
                                                                     {0.3f, 0.2f, 0.15f}));
  const uint32_t beam = b.Material("beam", NoiseTexture(MixSeed(seed, 26), 256, {0.25f, 0.22f, 0.2f},
                                                         {0.6f, 0.55f, 0.5f}, 8, 5));
  const uint32_t lamp = b.Material("lamp", Image(), {1.f, 0.95f, 0.8f}, {4.f, 3.4f, 2.5f});

  b.AxisFace({0, 0, 0}, {0, 1, 0}, X, Z, tiles, 2.f);
  for (int s = -1; s <= 1; s += 2) {
    b.AxisFace({s * X, 1.5f, 0}, {-float(s), 0, 0}, Z, 1.5f, panel, 3.f);
    b.AxisFace({s * X, (H + 3) / 2, 0}, {-float(s), 0, 0}, Z, (H - 3) / 2, upper, 3.f);
    b.AxisFace({0, 1.5f, s * Z}, {0, 0, -float(s)}, X, 1.5f, panel, 3.f);
    b.AxisFace({0, (H + 3) / 2, s * Z}, {0, 0, -float(s)}, X, (H - 3) / 2, upper, 3.f);
  }
  // Roof: 6 x 4 cells of 7 x 7.5 m; four of them are skylights (open).
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 4; ++j) {
      const bool skylight = (j == 1 || j == 2) && (i == 1 || i == 4);
      const V3 c(-X + 7.f * (float(i) + 0.5f), H, -Z + 7.5f * (float(j) + 0.5f));
      if (skylight) continue;
      b.AxisFace(c, {0, -1, 0}, 3.5f, 3.75f, ceiling, 2.5f);
      b.AxisFace(c + V3(0, 0.3f, 0), {0, 1, 0}, 3.5f, 3.75f, beam, 3.f);
    }
  // Pillars on the grid x in {-14, -7, 0, 7, 14}, z in {-7.5, 0, 7.5}; beams along the rows.
  for (int i = -2; i <= 2; ++i)
    for (int j = -1; j <= 1; ++j) {
      const float x = 7.f * float(i), z = 7.5f * float(j);
      b.Cylinder(x, z, 0.5f, 0, H - 0.6f, 20, pillar, 1.5f, false);
      out.walkable.blocked_discs.push_back({{x, z}, 0.5f});
    }
  for (int j = -1; j <= 1; ++j) b.Box({-X, H - 0.6f, 7.5f * float(j) - 0.3f}, {X, H, 7.5f * float(j) + 0.3f}, beam, 2.f);
  for (int i = -2; i <= 2; ++i) b.Box({7.f * float(i) - 0.3f, H - 0.6f, -Z}, {7.f * float(i) + 0.3f, H, Z}, beam, 2.f);
  // Posters and signs along the four walls.
  std::vector<float> along_x, along_z;
  for (int i = 0; i < 6; ++i) along_x.push_back(-X + 7.f * (float(i) + 0.5f));
  for (int j = 0; j < 4; ++j) along_z.push_back(-Z + 7.5f * (float(j) + 0.5f));
  PostersAndSigns(b, rng, seed, {0, 0, -Z}, {0, 0, 1}, along_x, 'N', 1.9f, 3.6f, 4000);
  PostersAndSigns(b, rng, seed, {0, 0, Z}, {0, 0, -1}, along_x, 'S', 1.9f, 3.6f, 4100);
  PostersAndSigns(b, rng, seed, {X, 0, 0}, {-1, 0, 0}, along_z, 'E', 1.9f, 3.6f, 4200);
  PostersAndSigns(b, rng, seed, {-X, 0, 0}, {1, 0, 0}, along_z, 'W', 1.9f, 3.6f, 4300);
  // Hanging lamps between the pillar rows.
  for (int i = 0; i < 6; ++i)
    for (int j = -1; j <= 1; j += 2) {
      const V3 c(-X + 7.f * (float(i) + 0.5f), 7.5f, 3.75f * float(j));
      b.Cylinder(c.x(), c.z(), 0.02f, c.y() + 0.08f, H - 0.6f, 6, beam, 1.f, false);
      AddLamp(b, out, lamp, c, 45.f, 18.f);
    }
  out.walkable.regions.push_back({{-X, -Z}, {X, Z}});
  out.route = {{-17.5f, -3.75f}, {17.5f, -3.75f}, {17.5f, 3.75f}, {-17.5f, 3.75f}};
  out.scene.lights.push_back(Sun(120.f, 55.f, 2.0f));
  out.day_ambient = V3(0.3f, 0.31f, 0.33f);
  return out;
}

SynthScene MakePeriodicHall(uint64_t seed) {
  SynthScene out;
  out.name = "hall-periodic";
  Builder b(out.scene, seed);
  Rng rng(MixSeed(seed, 400));
  // kPeriod: the floor's and ceiling's texture repeat and the pillars' spacing, so that a camera
  // moved by a whole period along x or z sees the same floor, ceiling and pillar row.
  const float X = 25.f, Z = 9.f, H = 6.f, kPeriod = 5.f, kRow = 2.5f;

  const uint32_t tiles = b.Material("floor_tiles", TileTexture(MixSeed(seed, 31), 512, 5, {0.62f, 0.5f, 0.38f},
                                                                {0.86f, 0.84f, 0.78f}, {0.22f, 0.2f, 0.18f}));
  const uint32_t ceiling = b.Material("ceiling", NoiseTexture(MixSeed(seed, 32), 512, {0.35f, 0.37f, 0.4f},
                                                               {0.88f, 0.87f, 0.84f}, 6, 6));
  const uint32_t wall = b.Material("wall_brick", BrickTexture(MixSeed(seed, 33), 512, 12, 5, {0.55f, 0.42f, 0.36f},
                                                               {0.78f, 0.76f, 0.72f}));
  const uint32_t upper = b.Material("upper_wall", NoiseTexture(MixSeed(seed, 34), 512, {0.42f, 0.48f, 0.52f},
                                                                {0.86f, 0.88f, 0.9f}, 10, 6));
  const uint32_t pillar = b.Material("pillar_marble", MarbleTexture(MixSeed(seed, 35), 512, {0.8f, 0.76f, 0.7f},
                                                                     {0.28f, 0.22f, 0.2f}));
  const uint32_t lamp = b.Material("lamp", Image(), {1.f, 0.95f, 0.8f}, {4.f, 3.4f, 2.5f});

  b.AxisFace({0, 0, 0}, {0, 1, 0}, X, Z, tiles, kPeriod, true);
  b.AxisFace({0, H, 0}, {0, -1, 0}, X, Z, ceiling, kPeriod, true);
  for (int s = -1; s <= 1; s += 2) {
    b.AxisFace({0, 1.5f, s * Z}, {0, 0, -float(s)}, X, 1.5f, wall, 3.f);
    b.AxisFace({0, (H + 3) / 2, s * Z}, {0, 0, -float(s)}, X, (H - 3) / 2, upper, 3.f);
    b.AxisFace({s * X, 1.5f, 0}, {-float(s), 0, 0}, Z, 1.5f, wall, 3.f);
    b.AxisFace({s * X, (H + 3) / 2, 0}, {-float(s), 0, 0}, Z, (H - 3) / 2, upper, 3.f);
  }
  // Two rows of identical pillars (the same texture coordinates on each), every period along x.
  for (int i = 0; i < int(2 * X / kPeriod); ++i)
    for (int s = -1; s <= 1; s += 2) {
      const float x = -X + kPeriod * (float(i) + 0.5f);
      b.Cylinder(x, s * kRow, 0.4f, 0, H, 20, pillar, 1.5f, false);
      out.walkable.blocked_discs.push_back({{x, s * kRow}, 0.4f});
    }
  // Posters and signs on the long walls, one per period; the end walls' own.
  std::vector<float> along_x, along_z = {-4.5f, 4.5f};
  for (int i = 0; i < int(2 * X / kPeriod); ++i) along_x.push_back(-X + kPeriod * (float(i) + 0.5f));
  PostersAndSigns(b, rng, seed, {0, 0, -Z}, {0, 0, 1}, along_x, 'N', 1.9f, 3.6f, 5000);
  PostersAndSigns(b, rng, seed, {0, 0, Z}, {0, 0, -1}, along_x, 'S', 1.9f, 3.6f, 5100);
  PostersAndSigns(b, rng, seed, {X, 0, 0}, {-1, 0, 0}, along_z, 'E', 1.9f, 3.6f, 5200);
  PostersAndSigns(b, rng, seed, {-X, 0, 0}, {1, 0, 0}, along_z, 'W', 1.9f, 3.6f, 5300);
  // Lamps under the ceiling between the pillars and the walls, every period (periodic too).
  for (int i = 0; i < int(2 * X / kPeriod); ++i)
    for (int s = -1; s <= 1; s += 2) AddLamp(b, out, lamp, {-X + kPeriod * float(i), H - 0.4f, s * 6.f}, 30.f, 14.f);
  out.walkable.regions.push_back({{-X, -Z}, {X, Z}});
  // References on the centre line, queries a period to either side of it (across a pillar row).
  out.route = {{-17.5f, 0}, {17.5f, 0}};
  out.route_open = true;
  out.query_offset = kPeriod;
  out.scene.lights.push_back(Sun(120.f, 55.f, 2.0f));  // shut out by the ceiling: day is the ambient
  out.day_ambient = V3(0.8f, 0.8f, 0.82f);
  return out;
}

std::vector<std::string> SynthSceneNames() { return {"atrium", "concourse", "hall", "hall-periodic"}; }

SynthScene MakeSynthScene(std::string_view name, uint64_t seed) {
  if (name == "atrium") return MakeAtrium(seed);
  if (name == "concourse") return MakeConcourse(seed);
  if (name == "hall") return MakeHall(seed);
  if (name == "hall-periodic") return MakePeriodicHall(seed);
  throw std::invalid_argument("unknown synthetic scene '" + std::string(name) + "' (atrium, concourse, hall, hall-periodic)");
}

}  // namespace vircam::synth
