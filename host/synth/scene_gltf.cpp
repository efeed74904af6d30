#include "host/synth/scene_gltf.h"

#include <algorithm>
#include <cctype>
#include <span>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <tiny_gltf.h>

#include "host/io/atomic_file.h"
#include "host/io/image_io.h"

namespace vircam::synth {
namespace {

namespace fs = std::filesystem;

// Appends raw floats / uints to the buffer (4-byte aligned) and returns the view's index.
int AddView(tinygltf::Model& model, const void* data, size_t bytes, int target) {
  tinygltf::Buffer& buf = model.buffers[0];
  const size_t offset = buf.data.size();
  buf.data.resize(offset + bytes);
  std::memcpy(buf.data.data() + offset, data, bytes);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = bytes;
  view.target = target;
  model.bufferViews.push_back(view);
  return int(model.bufferViews.size() - 1);
}

int AddAccessor(tinygltf::Model& model, int view, int component, int type, size_t count,
                std::vector<double> min = {}, std::vector<double> max = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = component;
  a.type = type;
  a.count = count;
  a.minValues = std::move(min);
  a.maxValues = std::move(max);
  model.accessors.push_back(a);
  return int(model.accessors.size() - 1);
}

// A file-name-safe form of a texture's name.
std::string SafeName(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
  if (out.size() > 40) out.resize(40);
  return out;
}

// Never let tinygltf write or embed images: the PNGs are written by us, atomically.
bool KeepUri(const std::string*, const std::string*, const tinygltf::Image*, bool, std::string*, void*) { return false; }

tinygltf::Value Numbers(std::initializer_list<double> v) {
  tinygltf::Value::Array a;
  for (double x : v) a.emplace_back(x);
  return tinygltf::Value(a);
}

tinygltf::Value WalkValue(const SceneWalk& w) {
  tinygltf::Value::Object o;
  tinygltf::Value::Array route, walkable, blocked, discs;
  for (const Vec2f& p : w.route) route.push_back(Numbers({p.x(), p.y()}));
  for (const auto& r : w.walkable.regions) walkable.push_back(Numbers({r.lo.x(), r.lo.y(), r.hi.x(), r.hi.y()}));
  for (const auto& r : w.walkable.blocked_rects) blocked.push_back(Numbers({r.lo.x(), r.lo.y(), r.hi.x(), r.hi.y()}));
  for (const auto& d : w.walkable.blocked_discs) discs.push_back(Numbers({d.center.x(), d.center.y(), d.radius}));
  o["route"] = tinygltf::Value(route);
  o["eye_height"] = tinygltf::Value(double(w.eye_height));
  o["walkable"] = tinygltf::Value(walkable);
  o["blocked"] = tinygltf::Value(blocked);
  o["blocked_discs"] = tinygltf::Value(discs);
  return tinygltf::Value(o);
}

}  // namespace

std::optional<SceneWalk> ReadSceneWalk(const fs::path& path) {
  auto fail = [&](const std::string& why) -> void { throw std::runtime_error(path.string() + ": " + why); };
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".gltf" && ext != ".glb") return std::nullopt;
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                           void*) { return true; },
                        nullptr);
  std::string err, warn;
  const bool ok = ext == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, path.string())
                                : loader.LoadASCIIFromFile(&model, &err, &warn, path.string());
  if (!ok) fail("cannot read glTF: " + (err.empty() ? std::string("unknown error") : err));
  if (model.scenes.empty()) return std::nullopt;
  const tinygltf::Scene& gs = model.scenes[size_t(std::clamp(model.defaultScene, 0, int(model.scenes.size()) - 1))];
  if (!gs.extras.IsObject() || !gs.extras.Has("vircam_synth")) return std::nullopt;
  const tinygltf::Value& b = gs.extras.Get("vircam_synth");
  if (!b.IsObject()) fail("the scene's vircam_synth extras are not an object");
  // A list of number tuples of `n` each.
  auto tuples = [&](const char* key, size_t n) {
    std::vector<std::vector<float>> out;
    if (!b.Has(key)) return out;
    const tinygltf::Value& a = b.Get(key);
    if (!a.IsArray()) fail(std::string("vircam_synth: '") + key + "' is not a list");
    for (size_t i = 0; i < a.ArrayLen(); ++i) {
      const tinygltf::Value& t = a.Get(int(i));
      std::vector<float> v;
      for (size_t k = 0; t.IsArray() && k < t.ArrayLen(); ++k)
        if (t.Get(int(k)).IsNumber()) v.push_back(float(t.Get(int(k)).GetNumberAsDouble()));
      bool finite = true;
      for (float x : v) finite &= std::isfinite(x);
      if (!t.IsArray() || t.ArrayLen() != n || v.size() != n || !finite)
        fail(std::string("vircam_synth: '") + key + "' entry " + std::to_string(i) + " is not " + std::to_string(n) +
             " finite numbers");
      out.push_back(v);
    }
    return out;
  };
  SceneWalk w;
  for (const auto& p : tuples("route", 2)) w.route.emplace_back(p[0], p[1]);
  if (w.route.size() < 2) fail("vircam_synth: 'route' needs at least 2 points [x, z]");
  if (b.Has("eye_height")) {
    const tinygltf::Value& h = b.Get("eye_height");
    if (!h.IsNumber() || !std::isfinite(h.GetNumberAsDouble())) fail("vircam_synth: 'eye_height' is not a number");
    w.eye_height = float(h.GetNumberAsDouble());
  }
  for (const auto& r : tuples("walkable", 4)) w.walkable.regions.push_back({{r[0], r[1]}, {r[2], r[3]}});
  for (const auto& r : tuples("blocked", 4)) w.walkable.blocked_rects.push_back({{r[0], r[1]}, {r[2], r[3]}});
  for (const auto& d : tuples("blocked_discs", 3)) w.walkable.blocked_discs.push_back({{d[0], d[1]}, d[2]});
  return w;
}

void WriteSceneGltf(const Scene& scene, const fs::path& path, const SceneWalk* walk) {
  const Mesh& mesh = scene.mesh;
  const size_t nv = mesh.positions.size();
  if (scene.triangle_material.size() != mesh.triangles.size())
    throw std::invalid_argument(path.string() + ": scene has " + std::to_string(scene.triangle_material.size()) +
                                " triangle materials for " + std::to_string(mesh.triangles.size()) + " triangles");
  for (uint32_t m : scene.triangle_material)
    if (m >= scene.materials.size())
      throw std::invalid_argument(path.string() + ": triangle material " + std::to_string(m) + " out of range");
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t)
      if (i >= nv) throw std::invalid_argument(path.string() + ": vertex index " + std::to_string(i) + " out of range");

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "vircam synth";
  model.buffers.resize(1);

  // Vertex attributes.
  tinygltf::Primitive proto;
  proto.mode = TINYGLTF_MODE_TRIANGLES;
  {
    std::vector<double> lo(3, 0), hi(3, 0);
    if (nv) {
      Eigen::Vector3f a = mesh.positions[0], b = mesh.positions[0];
      for (const auto& p : mesh.positions) {
        a = a.cwiseMin(p);
        b = b.cwiseMax(p);
      }
      lo = {a.x(), a.y(), a.z()};
      hi = {b.x(), b.y(), b.z()};
    }
    std::vector<float> flat;
    flat.reserve(nv * 4);
    for (const auto& p : mesh.positions) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
    proto.attributes["POSITION"] = AddAccessor(model, AddView(model, flat.data(), flat.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                               TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv, lo, hi);
    if (mesh.normals.size() == nv && nv) {
      flat.clear();
      for (const auto& n : mesh.normals) flat.insert(flat.end(), {n.x(), n.y(), n.z()});
      proto.attributes["NORMAL"] = AddAccessor(model, AddView(model, flat.data(), flat.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                               TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
    }
    if (mesh.uvs.size() == nv && nv) {
      flat.clear();
      for (const auto& t : mesh.uvs) flat.insert(flat.end(), {t.x(), t.y()});
      proto.attributes["TEXCOORD_0"] = AddAccessor(model, AddView(model, flat.data(), flat.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                                   TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, nv);
    }
    if (mesh.colors.size() == nv && nv) {
      flat.clear();
      for (const auto& c : mesh.colors) flat.insert(flat.end(), {c.x(), c.y(), c.z(), c.w()});
      proto.attributes["COLOR_0"] = AddAccessor(model, AddView(model, flat.data(), flat.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                                TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, nv);
    }
  }
  // One primitive per material used, in material order.
  tinygltf::Mesh gmesh;
  gmesh.name = "scene";
  std::map<uint32_t, std::vector<uint32_t>> by_material;
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    by_material[scene.triangle_material[t]].insert(by_material[scene.triangle_material[t]].end(),
                                                   mesh.triangles[t].begin(), mesh.triangles[t].end());
  for (const auto& [mat, idx] : by_material) {
    tinygltf::Primitive p = proto;
    p.material = int(mat);
    p.indices = AddAccessor(model, AddView(model, idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                            TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size());
    gmesh.primitives.push_back(p);
  }
  model.meshes.push_back(gmesh);

  // Textures: PNGs in <stem>_textures/.
  const std::string tex_dir = path.stem().string() + "_textures";
  tinygltf::Sampler sampler;
  sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
  sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
  sampler.wrapS = sampler.wrapT = TINYGLTF_TEXTURE_WRAP_REPEAT;
  model.samplers.push_back(sampler);
  std::vector<std::pair<fs::path, const Image*>> pngs;
  for (size_t i = 0; i < scene.textures.size(); ++i) {
    const Texture& t = scene.textures[i];
    std::string prefix = std::to_string(i);
    prefix = std::string(prefix.size() < 3 ? 3 - prefix.size() : 0, '0') + prefix + "_";
    const std::string file = prefix + SafeName(fs::path(t.name).stem().string()) + ".png";
    tinygltf::Image img;
    img.name = t.name;
    img.uri = tex_dir + "/" + file;
    img.mimeType = "image/png";
    model.images.push_back(img);
    tinygltf::Texture tex;
    tex.sampler = 0;
    tex.source = int(i);
    model.textures.push_back(tex);
    pngs.emplace_back(path.parent_path() / tex_dir / file, &t.image);
  }
  bool emissive_strength = false;
  for (const Material& m : scene.materials) {
    tinygltf::Material g;
    g.name = m.name;
    g.doubleSided = true;
    g.pbrMetallicRoughness.baseColorFactor = {m.base_color.x(), m.base_color.y(), m.base_color.z(), m.base_color.w()};
    g.pbrMetallicRoughness.metallicFactor = 0;
    g.pbrMetallicRoughness.roughnessFactor = 1;
    if (m.base_color_texture >= 0) {
      if (size_t(m.base_color_texture) >= scene.textures.size())
        throw std::invalid_argument(path.string() + ": material '" + m.name + "' names texture " +
                                    std::to_string(m.base_color_texture) + " of " + std::to_string(scene.textures.size()));
      g.pbrMetallicRoughness.baseColorTexture.index = m.base_color_texture;
    }
    const float peak = m.emissive.maxCoeff();
    if (peak > 0) {
      const float s = std::max(1.f, peak);
      g.emissiveFactor = {m.emissive.x() / s, m.emissive.y() / s, m.emissive.z() / s};
      if (s > 1) {
        tinygltf::Value::Object o;
        o["emissiveStrength"] = tinygltf::Value(double(s));
        g.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(o);
        emissive_strength = true;
      }
    } else {
      g.emissiveFactor = {0, 0, 0};
    }
    model.materials.push_back(g);
  }
  if (emissive_strength) model.extensionsUsed.push_back("KHR_materials_emissive_strength");

  // Nodes: the mesh, then one per light.
  tinygltf::Node mesh_node;
  mesh_node.name = "scene";
  mesh_node.mesh = 0;
  model.nodes.push_back(mesh_node);
  tinygltf::Scene gscene;
  gscene.nodes.push_back(0);
  auto rotation_of = [](const Eigen::Quaterniond& q) { return std::vector<double>{q.x(), q.y(), q.z(), q.w()}; };
  for (size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    tinygltf::Node n;
    tinygltf::Value::Object extras;
    if (!l.casts_shadows) extras["casts_shadows"] = tinygltf::Value(false);
    n.name = "light_" + std::to_string(i);
    const Eigen::Vector3d dir = l.direction.cast<double>().normalized();
    if (l.kind == Light::Kind::Area) {
      // vircam's own area light (docs/rendering.md): the node's x is `right`, -z the normal.
      const Eigen::Vector3d x = (l.right.cast<double>() - dir * dir.dot(l.right.cast<double>())).normalized();
      Eigen::Matrix3d r;
      r.col(0) = x;
      r.col(2) = -dir;
      r.col(1) = r.col(2).cross(x);
      n.rotation = rotation_of(Eigen::Quaterniond(r).normalized());
      n.translation = {l.position.x(), l.position.y(), l.position.z()};
      tinygltf::Value::Object a;
      a["width"] = tinygltf::Value(double(l.width));
      a["height"] = tinygltf::Value(double(l.height));
      a["radiance"] = tinygltf::Value(double(l.intensity));
      a["samples"] = tinygltf::Value(l.samples);
      a["color"] = tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(double(l.color.x())), tinygltf::Value(double(l.color.y())),
                                                          tinygltf::Value(double(l.color.z()))});
      extras["vircam_area_light"] = tinygltf::Value(a);
    } else {
      tinygltf::Light gl;
      gl.name = n.name;
      gl.type = l.kind == Light::Kind::Directional ? "directional" : (l.kind == Light::Kind::Spot ? "spot" : "point");
      gl.color = {l.color.x(), l.color.y(), l.color.z()};
      gl.intensity = l.intensity;
      if (l.kind != Light::Kind::Directional) {
        gl.range = l.range;
        n.translation = {l.position.x(), l.position.y(), l.position.z()};
      }
      if (l.kind != Light::Kind::Point)
        n.rotation = rotation_of(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), dir));
      if (l.kind == Light::Kind::Spot) {
        gl.spot.innerConeAngle = l.inner_cone;
        gl.spot.outerConeAngle = l.outer_cone;
      }
      tinygltf::Value::Object ext;
      ext["light"] = tinygltf::Value(int(model.lights.size()));
      n.extensions["KHR_lights_punctual"] = tinygltf::Value(ext);
      model.lights.push_back(gl);
    }
    if (!extras.empty()) n.extras = tinygltf::Value(extras);
    model.nodes.push_back(n);
    gscene.nodes.push_back(int(model.nodes.size() - 1));
  }
  if (walk) {
    tinygltf::Value::Object extras;
    extras["vircam_synth"] = WalkValue(*walk);
    gscene.extras = tinygltf::Value(extras);
  }
  model.scenes.push_back(gscene);
  model.defaultScene = 0;

  for (const auto& [file, image] : pngs) WriteImage(file, *image);
  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(KeepUri, nullptr);
  std::ostringstream os;
  if (!writer.WriteGltfSceneToStream(&model, os, true, false))
    throw std::runtime_error(path.string() + ": cannot serialize the glTF");
  const std::string text = os.str();
  WriteFileAtomic(path, std::as_bytes(std::span(text.data(), text.size())));
}

}  // namespace vircam::synth
