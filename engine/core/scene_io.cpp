// Scene reader (engine/core/scene_io.h): glTF materials, textures and lights through the node walk
// of engine/core/gltf_walk.h; other formats through ReadMesh with one default material.
#include "engine/core/scene_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include "engine/core/gltf_walk.h"

namespace vircam {
namespace {

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& why) {
  throw std::runtime_error(path.string() + ": " + why);
}

Material DefaultMaterial() {
  Material m;
  m.name = "default";
  return m;
}

Texture DecodedTexture(const std::filesystem::path& path, const tinygltf::Image& im, int index) {
  const std::string name = !im.uri.empty() ? im.uri : (!im.name.empty() ? im.name : "image " + std::to_string(index));
  if (im.width <= 0 || im.height <= 0 || im.image.empty())
    Fail(path, "texture image '" + name + "' could not be decoded (missing file or unsupported format)");
  if (im.component < 1 || im.component > 4 || (im.bits != 8 && im.bits != 16))
    Fail(path, "texture image '" + name + "' has " + std::to_string(im.component) + " channels of " +
                   std::to_string(im.bits) + " bits (need 1-4 channels of 8 or 16 bits)");
  const size_t n = size_t(im.width) * size_t(im.height);
  const size_t bytes = size_t(im.bits / 8);
  if (im.image.size() < n * size_t(im.component) * bytes) Fail(path, "texture image '" + name + "' is truncated");
  Texture t;
  t.name = name;
  const bool alpha = im.component == 4 || im.component == 2;
  t.image = Image(im.width, im.height, alpha ? 4 : 3, PixelType::U8);
  uint8_t* out = t.image.ptr<uint8_t>();
  for (size_t i = 0; i < n; ++i) {
    auto ch = [&](int c) -> uint8_t {
      const size_t at = (i * size_t(im.component) + size_t(c)) * bytes;
      return bytes == 1 ? im.image[at] : im.image[at + 1];  // 16-bit little-endian: the high byte
    };
    const int grey = im.component <= 2;
    for (int c = 0; c < 3; ++c) out[i * size_t(t.image.channels) + size_t(c)] = ch(grey ? 0 : c);
    if (alpha) out[i * 4 + 3] = ch(im.component - 1);
  }
  return t;
}

Scene ReadGltfScene(const std::filesystem::path& path, SceneFileStats& stats) {
  const tinygltf::Model model = gltf::Load(path, true);
  Scene scene;
  // Textures: one per glTF image that a base colour uses, decoded once.
  std::map<int, int> texture_of_image;
  auto texture_for = [&](int gltf_texture, const std::string& material) -> int {
    if (gltf_texture < 0) return -1;
    if (size_t(gltf_texture) >= model.textures.size())
      Fail(path, "material '" + material + "' uses texture " + std::to_string(gltf_texture) + ", but there are " +
                     std::to_string(model.textures.size()));
    const int source = model.textures[size_t(gltf_texture)].source;
    if (source < 0 || size_t(source) >= model.images.size())
      Fail(path, "texture " + std::to_string(gltf_texture) + " has no image (source " + std::to_string(source) + ")");
    auto it = texture_of_image.find(source);
    if (it != texture_of_image.end()) return it->second;
    scene.textures.push_back(DecodedTexture(path, model.images[size_t(source)], source));
    return texture_of_image[source] = int(scene.textures.size() - 1);
  };
  for (size_t i = 0; i < model.materials.size(); ++i) {
    const tinygltf::Material& gm = model.materials[i];
    Material m;
    m.name = gm.name.empty() ? "material " + std::to_string(i) : gm.name;
    const auto& f = gm.pbrMetallicRoughness.baseColorFactor;
    if (f.size() == 4) m.base_color = Eigen::Vector4f(float(f[0]), float(f[1]), float(f[2]), float(f[3]));
    m.base_color_texture = texture_for(gm.pbrMetallicRoughness.baseColorTexture.index, m.name);
    float strength = 1.f;
    if (auto it = gm.extensions.find("KHR_materials_emissive_strength"); it != gm.extensions.end() &&
                                                                         it->second.Has("emissiveStrength"))
      strength = float(it->second.Get("emissiveStrength").GetNumberAsDouble());
    if (gm.emissiveFactor.size() == 3)
      m.emissive = strength * Eigen::Vector3f(float(gm.emissiveFactor[0]), float(gm.emissiveFactor[1]), float(gm.emissiveFactor[2]));
    if (!m.base_color.allFinite() || !m.emissive.allFinite()) Fail(path, "material '" + m.name + "' has non-finite colours");
    scene.materials.push_back(m);
  }
  int default_material = -1;
  struct Piece {
    Mesh mesh;
    uint32_t material;
  };
  std::vector<Piece> pieces;
  gltf::WalkNodes(path, model, [&](int index, const tinygltf::Node& n, const Eigen::Matrix4d& world_from_node) {
    if (n.mesh >= 0) {
      for (const auto& prim : model.meshes[size_t(n.mesh)].primitives) {
        Mesh m = gltf::PrimitiveMesh(path, model, prim, world_from_node, size_t(n.mesh), stats.skipped_primitives);
        if (m.triangles.empty()) continue;
        int mat = prim.material;
        if (mat >= int(scene.materials.size()))
          Fail(path, "mesh " + std::to_string(n.mesh) + " uses material " + std::to_string(mat) + ", but there are " +
                         std::to_string(scene.materials.size()));
        if (mat < 0) {
          if (default_material < 0) {
            scene.materials.push_back(DefaultMaterial());
            default_material = int(scene.materials.size() - 1);
          }
          mat = default_material;
        }
        pieces.push_back({std::move(m), uint32_t(mat)});
      }
    }
    const Eigen::Matrix3d world_rot = world_from_node.topLeftCorner<3, 3>();
    const Eigen::Vector3f node_origin = world_from_node.topRightCorner<3, 1>().cast<float>();
    auto node_axis = [&](int k, const std::string& what) {
      const Eigen::Vector3d a = world_rot.col(k);
      if (!(a.norm() > 0) || !a.allFinite()) Fail(path, what + ": its node's transform is degenerate");
      return a;
    };
    // glTF has no shadow flag; vircam's writer (host/synth/scene_gltf.h) puts it in the node's extras.
    const bool has_extras = n.extras.IsObject();
    bool casts_shadows = true;
    if (has_extras && n.extras.Has("casts_shadows") && n.extras.Get("casts_shadows").IsBool())
      casts_shadows = n.extras.Get("casts_shadows").Get<bool>();
    auto check = [&](const Light& l, const std::string& what) {
      if (!l.color.allFinite() || !std::isfinite(l.intensity) || l.intensity < 0 || !(l.range >= 0) ||
          !l.position.allFinite())
        Fail(path, what + " has a non-finite or negative colour, intensity or range");
    };
    // vircam's area light (glTF has none): node extras {"vircam_area_light": {...}} (docs/rendering.md).
    if (has_extras && n.extras.Has("vircam_area_light")) {
      const std::string what = "node " + std::to_string(index) + "'s vircam_area_light";
      const tinygltf::Value& a = n.extras.Get("vircam_area_light");
      if (!a.IsObject()) Fail(path, what + " is not an object");
      auto number = [&](const char* key, double fallback) {
        if (!a.Has(key)) return fallback;
        const tinygltf::Value& v = a.Get(key);
        if (!v.IsNumber()) Fail(path, what + ": '" + key + "' is not a number");
        return v.GetNumberAsDouble();
      };
      Light l;
      l.kind = Light::Kind::Area;
      l.casts_shadows = casts_shadows;
      l.position = node_origin;
      const Eigen::Vector3d x = node_axis(0, what), y = node_axis(1, what), z = node_axis(2, what);
      l.direction = (-z).normalized().cast<float>();
      l.right = x.normalized().cast<float>();
      l.width = float(number("width", 1.0) * x.norm());
      l.height = float(number("height", 1.0) * y.norm());
      l.intensity = float(number("radiance", 1.0));
      const double samples = number("samples", 4.0);
      if (!(samples >= 1 && samples <= 16 && samples == std::floor(samples)))
        Fail(path, what + ": 'samples' must be a whole number 1..16 (shadow rays per side)");
      l.samples = int(samples);
      if (a.Has("color")) {
        const tinygltf::Value& c = a.Get("color");
        if (!c.IsArray() || c.ArrayLen() != 3 || !c.Get(0).IsNumber() || !c.Get(1).IsNumber() || !c.Get(2).IsNumber())
          Fail(path, what + ": 'color' must be 3 numbers");
        l.color = Eigen::Vector3f(float(c.Get(0).GetNumberAsDouble()), float(c.Get(1).GetNumberAsDouble()),
                                  float(c.Get(2).GetNumberAsDouble()));
      }
      if (!(l.width > 0 && l.height > 0 && std::isfinite(l.width) && std::isfinite(l.height)))
        Fail(path, what + ": width and height must be finite and > 0");
      check(l, what);
      scene.lights.push_back(l);
    }
    auto ext = n.extensions.find("KHR_lights_punctual");
    if (ext == n.extensions.end() || !ext->second.Has("light")) return;
    const int li = ext->second.Get("light").GetNumberAsInt();
    if (li < 0 || size_t(li) >= model.lights.size())
      Fail(path, "node " + std::to_string(index) + " uses light " + std::to_string(li) + ", but there are " +
                     std::to_string(model.lights.size()));
    const tinygltf::Light& gl = model.lights[size_t(li)];
    const std::string what = "light " + std::to_string(li);
    Light l;
    if (gl.color.size() == 3) l.color = Eigen::Vector3f(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
    l.intensity = float(gl.intensity);
    l.range = float(gl.range);
    if (gl.type == "directional") {
      l.kind = Light::Kind::Directional;
      l.direction = (-node_axis(2, what)).normalized().cast<float>();
    } else if (gl.type == "point") {
      l.kind = Light::Kind::Point;
      l.position = node_origin;
    } else if (gl.type == "spot") {
      // KHR_lights_punctual: the cone points along the node's -Z; scale does not change the cone.
      l.kind = Light::Kind::Spot;
      l.position = node_origin;
      l.direction = (-node_axis(2, what)).normalized().cast<float>();
      l.inner_cone = float(gl.spot.innerConeAngle);
      l.outer_cone = float(gl.spot.outerConeAngle);
      if (!(gl.spot.innerConeAngle >= 0 && gl.spot.innerConeAngle < gl.spot.outerConeAngle &&
            gl.spot.outerConeAngle <= M_PI / 2 + 1e-9))
        Fail(path, what + ": a spot light needs 0 <= innerConeAngle < outerConeAngle <= pi/2 (has " +
                       std::to_string(gl.spot.innerConeAngle) + ", " + std::to_string(gl.spot.outerConeAngle) + ")");
    } else {
      Fail(path, what + " has unknown type '" + gl.type + "'");
    }
    l.casts_shadows = casts_shadows;
    check(l, what);
    scene.lights.push_back(l);
  });
  // Joined into one mesh: an attribute that some pieces lack gets a neutral value there (Mesh::Append
  // would drop it): uv 0, colour white, normal 0 (the renderer then uses the geometric normal).
  bool any_normals = false, any_uvs = false, any_colors = false;
  for (const Piece& p : pieces) {
    any_normals |= !p.mesh.normals.empty();
    any_uvs |= !p.mesh.uvs.empty();
    any_colors |= !p.mesh.colors.empty();
  }
  for (Piece& p : pieces) {
    const size_t n = p.mesh.vertex_count();
    if (any_normals && p.mesh.normals.empty()) p.mesh.normals.assign(n, Eigen::Vector3f::Zero());
    if (any_uvs && p.mesh.uvs.empty()) p.mesh.uvs.assign(n, Eigen::Vector2f::Zero());
    if (any_colors && p.mesh.colors.empty()) p.mesh.colors.assign(n, Eigen::Vector4f::Ones());
    if (scene.mesh.triangles.empty() && scene.mesh.positions.empty()) {
      scene.mesh = std::move(p.mesh);
    } else {
      scene.mesh.Append(p.mesh);
    }
    scene.triangle_material.resize(scene.mesh.triangle_count(), p.material);
  }
  if (scene.materials.empty()) scene.materials.push_back(DefaultMaterial());
  return scene;
}

}  // namespace

Scene ReadScene(const std::filesystem::path& path, SceneFileStats* stats_out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) Fail(path, "cannot read scene: no such file");
  if (std::filesystem::file_size(path, ec) == 0) Fail(path, "cannot read scene: the file is empty");
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  SceneFileStats stats;
  Scene scene;
  if (ext == ".gltf" || ext == ".glb") {
    scene = ReadGltfScene(path, stats);
    std::vector<uint32_t> kept;
    static_cast<MeshStats&>(stats) = ValidateMesh(scene.mesh, path.string(), &kept);
    std::vector<uint32_t> materials(kept.size());
    for (size_t i = 0; i < kept.size(); ++i) materials[i] = scene.triangle_material[kept[i]];
    scene.triangle_material = std::move(materials);
    if (scene.mesh.triangles.empty()) Fail(path, "the scene has no (non-degenerate) triangles");
  } else {
    MeshFileStats ms;
    scene.mesh = ReadMesh(path, &ms);
    static_cast<MeshFileStats&>(stats) = ms;
    scene.materials.push_back(DefaultMaterial());
    scene.triangle_material.assign(scene.mesh.triangle_count(), 0);
  }
  if (stats_out) *stats_out = stats;
  return scene;
}

}  // namespace vircam
