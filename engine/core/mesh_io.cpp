// Mesh readers (engine/core/mesh_io.h): glTF through tinygltf, everything else through assimp.
#include "engine/core/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <tiny_gltf.h>

#include "engine/core/gltf_walk.h"
#include "engine/core/names.h"

namespace vircam {
namespace {

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& why) {
  throw std::runtime_error(path.string() + ": " + why);
}

// ---- glTF ------------------------------------------------------------------------------------

Eigen::Matrix4d NodeMatrix(const tinygltf::Node& n) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = n.matrix[size_t(c) * 4 + r];  // column-major
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (n.translation.size() == 3) t.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)  // glTF stores (x, y, z, w)
    t.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized());
  if (n.scale.size() == 3) t.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return t.matrix();
}

struct GltfReader {
  const std::filesystem::path& path;
  const tinygltf::Model& model;

  // Element `i` of an accessor as up to 4 doubles (normalized integers scaled to 0..1).
  struct View {
    const tinygltf::Accessor* acc = nullptr;
    const unsigned char* base = nullptr;
    size_t stride = 0;
    int comps = 0;
  };
  View Open(int accessor, const char* what) const {
    if (accessor < 0 || size_t(accessor) >= model.accessors.size()) Fail(path, std::string(what) + ": no such accessor");
    const tinygltf::Accessor& a = model.accessors[size_t(accessor)];
    if (a.sparse.isSparse) Fail(path, std::string(what) + ": sparse accessors are not supported");
    if (a.bufferView < 0 || size_t(a.bufferView) >= model.bufferViews.size())
      Fail(path, std::string(what) + ": accessor without a buffer view");
    const tinygltf::BufferView& bv = model.bufferViews[size_t(a.bufferView)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size()) Fail(path, std::string(what) + ": bad buffer");
    const tinygltf::Buffer& buf = model.buffers[size_t(bv.buffer)];
    const int comps = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    const int csize = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
    if (comps <= 0 || csize <= 0) Fail(path, std::string(what) + ": bad accessor type");
    const size_t stride = size_t(a.ByteStride(bv));
    const size_t begin = bv.byteOffset + a.byteOffset;
    const size_t need = a.count == 0 ? 0 : begin + (a.count - 1) * stride + size_t(comps) * csize;
    if (bv.byteOffset + bv.byteLength > buf.data.size() || need > buf.data.size() ||
        (a.count > 0 && need > bv.byteOffset + bv.byteLength))
      Fail(path, std::string(what) + ": accessor reads past the end of its buffer");
    return {&a, buf.data.data() + begin, stride, comps};
  }
  double Component(const View& v, size_t i, int c) const {
    const unsigned char* p = v.base + i * v.stride;
    auto rd = [&](auto t) {
      decltype(t) x;
      std::memcpy(&x, p + size_t(c) * sizeof x, sizeof x);
      return x;
    };
    const bool norm = v.acc->normalized;
    switch (v.acc->componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: return rd(float{});
      case TINYGLTF_COMPONENT_TYPE_DOUBLE: return rd(double{});
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return norm ? rd(uint8_t{}) / 255.0 : rd(uint8_t{});
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return norm ? rd(uint16_t{}) / 65535.0 : rd(uint16_t{});
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return rd(uint32_t{});
      case TINYGLTF_COMPONENT_TYPE_BYTE: return norm ? std::max(rd(int8_t{}) / 127.0, -1.0) : rd(int8_t{});
      case TINYGLTF_COMPONENT_TYPE_SHORT: return norm ? std::max(rd(int16_t{}) / 32767.0, -1.0) : rd(int16_t{});
    }
    Fail(path, "unknown accessor component type " + std::to_string(v.acc->componentType));
  }

  Mesh Primitive(const tinygltf::Primitive& prim, const Eigen::Matrix4d& world_from_node, size_t mesh_index,
                 size_t& skipped) {
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      ++skipped;
      return {};
    }
    const std::string where = "mesh " + std::to_string(mesh_index);
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) Fail(path, where + ": a primitive without POSITION");
    const View pos = Open(pos_it->second, "POSITION");
    if (pos.comps != 3) Fail(path, where + ": POSITION is not VEC3");
    Mesh m;
    const size_t n = pos.acc->count;
    m.positions.resize(n);
    const Eigen::Matrix3d linear = world_from_node.topLeftCorner<3, 3>();
    const Eigen::Vector3d shift = world_from_node.topRightCorner<3, 1>();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p(Component(pos, i, 0), Component(pos, i, 1), Component(pos, i, 2));
      m.positions[i] = (linear * p + shift).cast<float>();
    }
    if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
      const View v = Open(it->second, "NORMAL");
      if (v.comps == 3 && v.acc->count == n) {
        const Eigen::Matrix3d normal_from_node = linear.inverse().transpose();
        m.normals.resize(n);
        for (size_t i = 0; i < n; ++i)
          m.normals[i] = (normal_from_node * Eigen::Vector3d(Component(v, i, 0), Component(v, i, 1), Component(v, i, 2)))
                             .normalized()
                             .cast<float>();
      }
    }
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
      const View v = Open(it->second, "TEXCOORD_0");
      if (v.comps == 2 && v.acc->count == n) {
        m.uvs.resize(n);
        for (size_t i = 0; i < n; ++i) m.uvs[i] = Eigen::Vector2f(float(Component(v, i, 0)), float(Component(v, i, 1)));
      }
    }
    if (auto it = prim.attributes.find("COLOR_0"); it != prim.attributes.end()) {
      const View v = Open(it->second, "COLOR_0");
      if ((v.comps == 3 || v.comps == 4) && v.acc->count == n) {
        m.colors.resize(n);
        for (size_t i = 0; i < n; ++i)
          m.colors[i] = Eigen::Vector4f(float(Component(v, i, 0)), float(Component(v, i, 1)), float(Component(v, i, 2)),
                                        v.comps == 4 ? float(Component(v, i, 3)) : 1.f);
      }
    }
    std::vector<uint32_t> idx;
    if (prim.indices >= 0) {
      const View v = Open(prim.indices, "indices");
      if (v.comps != 1) Fail(path, where + ": indices are not SCALAR");
      idx.resize(v.acc->count);
      for (size_t i = 0; i < idx.size(); ++i) {
        const double x = Component(v, i, 0);
        idx[i] = x >= 0 && x < 4294967296.0 ? uint32_t(x) : UINT32_MAX;
      }
    } else {
      idx.resize(n);
      for (size_t i = 0; i < n; ++i) idx[i] = uint32_t(i);
    }
    // A negative determinant mirrors the node: flip the winding so fronts stay fronts.
    const bool flip = linear.determinant() < 0;
    auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
      m.triangles.push_back(flip ? std::array<uint32_t, 3>{a, c, b} : std::array<uint32_t, 3>{a, b, c});
    };
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      for (size_t i = 0; i + 2 < idx.size(); i += 3) add(idx[i], idx[i + 1], idx[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t i = 0; i + 2 < idx.size(); ++i)
        (i % 2 == 0) ? add(idx[i], idx[i + 1], idx[i + 2]) : add(idx[i + 1], idx[i], idx[i + 2]);
    } else {
      for (size_t i = 1; i + 1 < idx.size(); ++i) add(idx[0], idx[i], idx[i + 1]);
    }
    // Indices are checked per primitive, before they are shifted into the joined mesh.
    for (size_t t = 0; t < m.triangles.size(); ++t)
      for (uint32_t v : m.triangles[t])
        if (v >= n)
          Fail(path, where + ": triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) + ", but there are " +
                         std::to_string(n) + " vertices");
    return m;
  }

  void Node(int index, const Eigen::Matrix4d& world_from_parent, int depth, const gltf::NodeVisitor& visit) const {
    if (index < 0 || size_t(index) >= model.nodes.size()) Fail(path, "node " + std::to_string(index) + " does not exist");
    if (depth > 256) Fail(path, "the node hierarchy is deeper than 256 (a cycle?)");
    const tinygltf::Node& n = model.nodes[size_t(index)];
    const Eigen::Matrix4d world_from_node = world_from_parent * NodeMatrix(n);
    if (n.mesh >= 0 && size_t(n.mesh) >= model.meshes.size())
      Fail(path, "node " + std::to_string(index) + " names a missing mesh");
    visit(index, n, world_from_node);
    for (int child : n.children) Node(child, world_from_node, depth + 1, visit);
  }
};

}  // namespace

namespace gltf {

Mesh PrimitiveMesh(const std::filesystem::path& path, const tinygltf::Model& model, const tinygltf::Primitive& prim,
                   const Eigen::Matrix4d& world_from_node, size_t mesh_index, size_t& skipped) {
  return GltfReader{path, model}.Primitive(prim, world_from_node, mesh_index, skipped);
}

void WalkNodes(const std::filesystem::path& path, const tinygltf::Model& model, const NodeVisitor& visit) {
  const GltfReader r{path, model};
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const size_t s = model.defaultScene >= 0 && size_t(model.defaultScene) < model.scenes.size() ? size_t(model.defaultScene) : 0;
    roots = model.scenes[s].nodes;
  } else {  // no scene: every node that is nobody's child
    std::vector<bool> child(model.nodes.size(), false);
    for (const auto& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = true;
    for (size_t i = 0; i < child.size(); ++i)
      if (!child[i]) roots.push_back(int(i));
  }
  for (int root : roots) r.Node(root, Eigen::Matrix4d::Identity(), 0, visit);
}

}  // namespace gltf

namespace {

Mesh ReadGltf(const std::filesystem::path& path, MeshFileStats& stats) {
  const tinygltf::Model model = gltf::Load(path, false);
  Mesh out;
  gltf::WalkNodes(path, model, [&](int, const tinygltf::Node& n, const Eigen::Matrix4d& world_from_node) {
    if (n.mesh < 0) return;
    for (const auto& prim : model.meshes[size_t(n.mesh)].primitives)
      out.Append(gltf::PrimitiveMesh(path, model, prim, world_from_node, size_t(n.mesh), stats.skipped_primitives));
  });
  return out;
}

// ---- assimp ----------------------------------------------------------------------------------

void AddAssimpNode(const aiScene* scene, const aiNode* node, const aiMatrix4x4& world_from_parent, Mesh& out,
                   const std::filesystem::path& path) {
  const aiMatrix4x4 world_from_node = world_from_parent * node->mTransformation;
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = world_from_node[r][c];
  const Eigen::Matrix3d linear = m.topLeftCorner<3, 3>();
  const Eigen::Matrix3d normal_from_node = linear.inverse().transpose();
  const bool flip = linear.determinant() < 0;
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* am = scene->mMeshes[node->mMeshes[k]];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    Mesh mesh;
    mesh.positions.resize(am->mNumVertices);
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      const aiVector3D& p = am->mVertices[i];
      mesh.positions[i] = (linear * Eigen::Vector3d(p.x, p.y, p.z) + m.topRightCorner<3, 1>()).cast<float>();
    }
    if (am->HasNormals()) {
      mesh.normals.resize(am->mNumVertices);
      for (unsigned i = 0; i < am->mNumVertices; ++i) {
        const aiVector3D& p = am->mNormals[i];
        mesh.normals[i] = (normal_from_node * Eigen::Vector3d(p.x, p.y, p.z)).normalized().cast<float>();
      }
    }
    if (am->HasTextureCoords(0)) {
      mesh.uvs.resize(am->mNumVertices);
      for (unsigned i = 0; i < am->mNumVertices; ++i)
        mesh.uvs[i] = Eigen::Vector2f(am->mTextureCoords[0][i].x, am->mTextureCoords[0][i].y);
    }
    if (am->HasVertexColors(0)) {
      mesh.colors.resize(am->mNumVertices);
      for (unsigned i = 0; i < am->mNumVertices; ++i) {
        const aiColor4D& c = am->mColors[0][i];
        mesh.colors[i] = Eigen::Vector4f(c.r, c.g, c.b, c.a);
      }
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines of a mixed mesh
      for (unsigned j = 0; j < 3; ++j)
        if (face.mIndices[j] >= am->mNumVertices)
          Fail(path, "face " + std::to_string(f) + " uses vertex " + std::to_string(face.mIndices[j]) +
                         ", but there are " + std::to_string(am->mNumVertices) + " vertices");
      const auto* ix = face.mIndices;
      mesh.triangles.push_back(flip ? std::array<uint32_t, 3>{ix[0], ix[2], ix[1]}
                                    : std::array<uint32_t, 3>{ix[0], ix[1], ix[2]});
    }
    out.Append(mesh);
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) AddAssimpNode(scene, node->mChildren[c], world_from_node, out, path);
}

// An ASCII PLY body holds numbers only. Debian 12's assimp (5.2) leaks the mesh it was filling
// when a value after the first vertex does not parse ("-", "1e": found by tests/fuzz/mesh_fuzz.cpp),
// so every whitespace-separated token after the end_header line must be a whole number as
// std::from_chars reads it (no leading '+', which assimp does not read either); the error names its
// line. One streaming pass, nothing allocated per token.
void CheckPlyAsciiBody(const std::filesystem::path& path, std::ifstream& in, size_t line_number) {
  std::string token, chunk(1 << 20, '\0');
  const auto check = [&] {
    double v = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (end != token.data() + token.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
      Fail(path, "cannot read mesh: PLY line " + std::to_string(line_number) + ": \"" + token.substr(0, 32) +
                     "\" is not a number");
    token.clear();
  };
  while (in.read(chunk.data(), std::streamsize(chunk.size())) || in.gcount() > 0) {
    const size_t n = size_t(in.gcount());
    for (size_t i = 0; i < n; ++i) {
      const char c = chunk[i];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        if (!token.empty()) check();
        line_number += c == '\n';
      } else if (token.size() < 64) {  // longer ones are not numbers; keep the first 64 bytes
        token.push_back(c);
      } else {
        token.push_back('?');
        check();
      }
    }
  }
  if (!token.empty()) check();
}

// The bytes one value of a PLY property type takes in a binary body (the PLY format's types and
// their sized aliases); 1 for a name that is none of them.
uint64_t PlyTypeBytes(const std::string& type) {
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32") return 4;
  if (type == "double" || type == "float64") return 8;
  return 1;
}

// Debian 12's assimp (5.2) loops for ever on a PLY header cut before its end_header line, and
// writes past its vertex array for a header that declares the vertex element twice (valgrind:
// invalid write inside Importer::ReadFile; both found by tests/fuzz/mesh_fuzz.cpp), so the header
// is checked first: its end_header line within 64 KiB (real headers are a few hundred bytes) and
// ended by a line break, each element line whole and named once, its count within what the body
// can hold; then an ASCII body (CheckPlyAsciiBody).
void CheckPlyHeader(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(64 << 10, '\0');
  in.read(head.data(), std::streamsize(head.size()));
  head.resize(size_t(in.gcount()));
  const size_t end = head.find("end_header");
  if (head.rfind("ply", 0) != 0 || end == std::string::npos || end == 0 || (head[end - 1] != '\n' && head[end - 1] != '\r'))
    Fail(path, "cannot read mesh: not a PLY header (\"ply\" ... an \"end_header\" line in the first 64 KiB)");
  // A line that only starts with end_header ("end_header*") is not the end to assimp, which then
  // reads a binary body as header and crashes (a SEGV found by tests/fuzz/mesh_fuzz.cpp).
  for (size_t i = end + 10; i < head.size() && head[i] != '\n'; ++i)
    if (head[i] != ' ' && head[i] != '\t' && head[i] != '\r')
      Fail(path, "cannot read mesh: the PLY header's end_header line holds more than end_header");
  // A header is text: a NUL in "format ascii\0..." hid the word ascii from the checks below while
  // assimp still read the body as ASCII, and leaked on it (found by tests/fuzz/mesh_fuzz.cpp).
  for (size_t i = 0; i < end; ++i)
    if (const unsigned char c = static_cast<unsigned char>(head[i]); c < 0x20 && !std::isspace(c))
      Fail(path, "cannot read mesh: the PLY header holds a control byte (" + std::to_string(c) + ") at byte " +
                     std::to_string(i));
  // The body starts after the end_header line's newline. Without one (end_header the file's last
  // bytes), assimp's line reader can spin for ever: "ply", "format ascii 1.0", a line of 11 bytes
  // (not a comment), "end_header" does (two hangs found by tests/fuzz/mesh_fuzz.cpp).
  const size_t newline = head.find('\n', end);
  if (newline == std::string::npos)
    Fail(path, "cannot read mesh: the PLY header's end_header line does not end with a line break");
  std::istringstream lines(head.substr(0, end));
  struct Element {
    std::string name;
    uint64_t count = 0;
    std::string count_text;  // its digits, for the error
    uint64_t properties = 0;
    uint64_t binary_bytes = 0;  // of one instance: each property's size, a list's count's
  };
  std::vector<Element> elements;
  bool ascii = false;
  size_t header_lines = 0;
  for (std::string line, word, name; std::getline(lines, line);) {
    ++header_lines;
    std::istringstream words(line);
    if (!(words >> word)) continue;
    if (word == "format" && words >> name) ascii = ascii || name == "ascii";
    if (word == "property" && !elements.empty() && words >> name) {
      if (name == "list") words >> name;  // a list holds at least its count
      ++elements.back().properties;
      elements.back().binary_bytes += PlyTypeBytes(name);
    }
    if (word != "element") continue;
    // "element <name> <count>" and nothing else, as the format writes it, so that the count checked
    // below is the one assimp reads.
    std::string count, more;
    const bool three = words >> name >> count && !(words >> more);
    if (!three || count.find_first_not_of("0123456789") != std::string::npos)
      Fail(path, "cannot read mesh: PLY header line " + std::to_string(header_lines) +
                     ": an element line holds \"element\", a name and a count, not \"" + line.substr(0, 64) + "\"");
    for (const Element& e : elements)
      if (e.name == name) Fail(path, "cannot read mesh: the PLY header declares the element \"" + name + "\" twice");
    Element e;
    e.name = name;
    e.count_text = count.substr(0, 32);
    // Too many digits for 64 bits is more than any body holds.
    if (std::from_chars(count.data(), count.data() + count.size(), e.count).ec == std::errc::result_out_of_range)
      e.count = UINT64_MAX;
    elements.push_back(e);
  }
  // Assimp walks an element's every instance even past the end of the file, one seek each: hours
  // for "element face 46666666666666" (a hang found by tests/fuzz/mesh_fuzz.cpp). An instance
  // takes at least its properties' binary sizes, or one number of 1 byte per property in ASCII,
  // and at least 1 byte even without properties; so the counts must fit in the body's bytes.
  in.clear();
  in.seekg(0, std::ios::end);
  const uint64_t file_bytes = uint64_t(std::max<std::streamoff>(in.tellg(), 0));
  const uint64_t body_bytes = file_bytes - std::min<uint64_t>(file_bytes, newline + 1);
  uint64_t needed = 0;
  for (const Element& e : elements) {
    const uint64_t each = std::max<uint64_t>(ascii ? e.properties : e.binary_bytes, 1);
    if (e.count > body_bytes || e.count * each > body_bytes - std::min(needed, body_bytes))
      Fail(path, "cannot read mesh: the PLY header's element \"" + e.name + "\" counts " + e.count_text +
                     " instances, more than the " + std::to_string(body_bytes) + " bytes after its header hold");
    needed += e.count * each;
  }
  if (!ascii) return;
  in.clear();
  in.seekg(std::streamoff(newline + 1));
  CheckPlyAsciiBody(path, in, header_lines + 2);
}

// Debian 12's assimp (5.2) allocates the vertex and face counts an OFF header claims before it
// reads them (45 GB for a 41-byte file found by tests/fuzz/mesh_fuzz.cpp), and crashes on a face
// line that does not start with its vertex count (a SEGV inside Importer::ReadFile, found the
// same way). So the file is checked first, in one pass, as assimp reads it, line by line ('#'
// starts a comment, blank lines are skipped): the header [ST][C][N][4][n]OFF (with n, then the
// dimension), the counts "vertices faces [edges]" (on the header's line or the next), then one
// line per vertex with at least 3 numbers and one per face: its vertex count n (1..9: assimp drops
// larger faces) and n vertex indices, each below the vertex count. Colours after them are allowed.
// Counts the file cannot hold end in "the file ends after ...": nothing is allocated per count.
void CheckOffHeader(const std::filesystem::path& path) {
  const auto integer = [](const std::string& t, uint64_t& v) {
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return ec == std::errc() && end == t.data() + t.size();
  };
  const auto number = [](const std::string& t) {
    char* end = nullptr;
    std::strtod(t.c_str(), &end);
    return !t.empty() && end == t.c_str() + t.size();
  };
  std::ifstream in(path, std::ios::binary);
  std::string line, token;
  size_t line_number = 0;
  const auto strip_comment = [&] {
    ++line_number;
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
  };
  // The header and the counts, token by token.
  uint64_t vertices = 0, faces = 0;
  int state = 0;  // 0: expect the header or the first count, 1: the dimension, 2: vertices, 3: faces, 4: past them
  bool first = true;
  while (state != 4 && std::getline(in, line)) {
    strip_comment();
    std::istringstream words(line);
    while (state != 4 && words >> token) {  // the rest of the counts' line (edges) is not a vertex
      if (first && token.size() >= 3 && token.compare(token.size() - 3, 3, "OFF") == 0) {
        first = false;
        if (token.find('n') != std::string::npos) state = 1;
        continue;
      }
      first = false;
      if (state == 1) {
        state = 0;
        continue;
      }
      uint64_t& v = state == 0 || state == 2 ? vertices : faces;
      if (!integer(token, v))
        Fail(path, std::string("cannot read mesh: the OFF header has no ") + (state == 3 ? "face" : "vertex") + " count");
      state = state == 3 ? 4 : 3;
    }
  }
  if (state != 4) Fail(path, std::string("cannot read mesh: the OFF header has no ") + (state == 3 ? "face" : "vertex") + " count");
  // Then the lines after the counts' line: one per vertex, one per face.
  std::vector<std::string> t;
  auto next_line = [&]() {
    while (std::getline(in, line)) {
      strip_comment();
      std::istringstream words(line);
      t.clear();
      while (t.size() < 16 && words >> token) t.push_back(token);
      if (!t.empty()) return true;
    }
    return false;
  };
  auto fail = [&](const std::string& why) {
    Fail(path, "cannot read mesh: OFF line " + std::to_string(line_number) + ": " + why);
  };
  auto ends_after = [&](uint64_t done, uint64_t count, const char* what) {
    Fail(path, "cannot read mesh: the OFF header claims " + std::to_string(vertices) + " vertices and " + std::to_string(faces) +
                   " faces, but the file ends after " + std::to_string(done) + " of its " + std::to_string(count) + " " + what);
  };
  for (uint64_t v = 0; v < vertices; ++v) {
    if (!next_line()) ends_after(v, vertices, "vertices");
    if (t.size() < 3 || !number(t[0]) || !number(t[1]) || !number(t[2])) fail("vertex " + std::to_string(v) + " needs 3 numbers");
  }
  for (uint64_t f = 0; f < faces; ++f) {
    if (!next_line()) ends_after(f, faces, "faces");
    uint64_t n = 0;
    if (!integer(t[0], n) || n < 1 || n > 9) fail("face " + std::to_string(f) + " must start with its vertex count, 1 to 9 (\"" + t[0] + "\")");
    if (t.size() < 1 + n) fail("face " + std::to_string(f) + " has fewer than its " + std::to_string(n) + " vertex indices");
    for (uint64_t k = 1; k <= n; ++k) {
      uint64_t idx = 0;
      if (!integer(t[k], idx) || idx >= vertices)
        fail("face " + std::to_string(f) + ": \"" + t[k] + "\" is not a vertex index below " + std::to_string(vertices));
    }
  }
}

// Debian 12's assimp (5.2) corrupts its heap on an OBJ face whose relative (negative) index
// reaches before the first vertex (`f -4 -1 -2 -3` after one `v`, found by tests/fuzz/mesh_fuzz.cpp:
// an ASan allocator check failed in assimp's delete). So the indices of every face, line and point
// (f, l, p: v[/vt[/vn]]) are checked first, as OBJ defines them: nonzero integers, positive ones
// counted from the first v / vt / vn of the file, negative ones back from the last one defined
// before the line; each must name one that exists. Words that assimp would take for one of these
// statements by their first letter are refused.
void CheckObjIndices(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line, token;
  int64_t count[3] = {0, 0, 0};  // v, vt, vn defined so far
  static const char* const kKind[3] = {"vertex", "texture coordinate", "normal"};
  for (size_t next = 1; std::getline(in, line);) {
    const size_t number = next++;
    // Assimp joins a line that ends with a backslash to the next one, as they stand.
    for (std::string more; !line.empty();) {
      const size_t cut = line.back() == '\r' ? line.size() - 1 : line.size();
      if (cut == 0 || line[cut - 1] != '\\' || !std::getline(in, more)) break;
      line.resize(cut - 1);
      line += more;
      ++next;
    }
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    if (!(words >> token)) continue;
    if (token == "mtllib") {
      // Assimp 5.2 leaks when a material library names a folder (`mtllib sub/`, `mtllib .`; found
      // by tests/fuzz/mesh_fuzz.cpp). vircam reads no OBJ materials, so a folder is refused; the
      // name as assimp reads it ends at a NUL byte, as a C string does.
      std::string rest;
      std::getline(words >> std::ws, rest);
      const std::string first = rest.substr(0, rest.find_first_of(" \t\r"));
      for (std::string name : {first, rest}) {
        name.resize(std::min(name.find('\0'), name.find_last_not_of(" \t\r") + 1));
        std::error_code ec;
        if (!name.empty() && (name.back() == '/' || std::filesystem::is_directory(path.parent_path() / name, ec)))
          Fail(path, "cannot read mesh: OBJ line " + std::to_string(number) + ": mtllib \"" + name.substr(0, 64) +
                         "\" is a folder, not a material library");
      }
      continue;
    }
    if (token == "v" || token == "vt" || token == "vn") {
      // Numbers only, at least 3 for v / vn (x y z [w | r g b]) and 1 for vt: assimp leaked its
      // meshes after a `v` line of fewer (found by tests/fuzz/mesh_fuzz.cpp).
      const std::string keyword = token;
      int numbers = 0;
      for (; words >> token; ++numbers) {
        char* end = nullptr;
        std::strtod(token.c_str(), &end);
        if (end != token.c_str() + token.size())
          Fail(path, "cannot read mesh: OBJ line " + std::to_string(number) + ": " + keyword + " value \"" +
                         token.substr(0, 32) + "\" is not a number");
      }
      if (numbers < (keyword == "vt" ? 1 : 3))
        Fail(path, "cannot read mesh: OBJ line " + std::to_string(number) + ": " + keyword + " needs " +
                       (keyword == "vt" ? "1 number (u [v [w]])" : "3 numbers (x y z)") + ", not " + std::to_string(numbers));
      ++count[keyword == "v" ? 0 : keyword == "vt" ? 1 : 2];
      continue;
    }
    if (token != "f" && token != "l" && token != "p" && token != "fo") {
      // Assimp goes by a line's first letter: "fx 1 2 3" and "f1 2 3 4" are faces to it, "lod 1" a
      // line, whose indices the check above would skip (an OBJ whose "f2 3" named a missing vertex
      // made it leak, found by tests/fuzz/mesh_fuzz.cpp). So such a word is refused.
      static const char* const kRead[] = {"face", "line", "point", "vertex"};
      if (const char* c = std::strchr("flpv", token[0]); c && *c && token != "vp")
        Fail(path, "cannot read mesh: OBJ line " + std::to_string(number) + ": \"" + token.substr(0, 32) +
                       "\" is not an OBJ statement (assimp would read the line as a " + kRead[c - "flpv"] + ")");
      continue;
    }
    const std::string keyword = token;
    while (words >> token) {
      size_t start = 0;
      for (int part = 0; part < 3 && start <= token.size(); ++part) {
        const size_t slash = token.find('/', start);
        const std::string index = token.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
        start = slash == std::string::npos ? token.size() + 1 : slash + 1;
        if (index.empty() && part > 0) continue;  // "1//3": no texture coordinate
        int64_t i = 0;
        const auto [end, ec] = std::from_chars(index.data(), index.data() + index.size(), i);
        const bool ok = ec == std::errc() && end == index.data() + index.size() && i != 0 &&
                        (i > 0 ? i <= count[part] : -i <= count[part]);
        if (!ok)
          Fail(path, "cannot read mesh: OBJ line " + std::to_string(number) + ": " + keyword + " index \"" + index +
                         "\" names no " + kKind[part] + " (" + std::to_string(count[part]) + " defined before the line)");
      }
    }
  }
}

void CheckAssimpFaces(const std::filesystem::path& path, const aiScene* scene) {
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    bool polygons = false;
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices == 0) Fail(path, "cannot read mesh: face " + std::to_string(f) + " has no vertices");
      polygons |= face.mNumIndices > 3;
      for (unsigned j = 0; j < face.mNumIndices; ++j)
        if (face.mIndices[j] >= am->mNumVertices)
          Fail(path, "cannot read mesh: face " + std::to_string(f) + " uses vertex " + std::to_string(face.mIndices[j]) +
                         ", but there are " + std::to_string(am->mNumVertices) + " vertices");
    }
    if ((am->mPrimitiveTypes & aiPrimitiveType_POLYGON) && !polygons)
      Fail(path, "cannot read mesh: its faces do not match the primitive types assimp read for them");
  }
}

Mesh ReadAssimp(const std::filesystem::path& path) {
  if (Lower(path.extension().string()) == ".ply") CheckPlyHeader(path);
  if (Lower(path.extension().string()) == ".off") CheckOffHeader(path);
  if (Lower(path.extension().string()) == ".obj") CheckObjIndices(path);
  Assimp::Importer importer;
  // Only triangulation: ValidateMesh gives vircam's own errors, and aiProcess_JoinIdenticalVertices
  // silently drops NaN vertices (remapping the faces that used them). PLY keeps its indexed
  // vertices; OBJ faces get their own vertices (equal positions, so still watertight).
  // Read, check the faces, then triangulate (as ReadFile(path, aiProcess_Triangulate) would): assimp's
  // triangulation reads past the vertices for an index out of range, and aborts (an ai_assert) for
  // a mesh whose primitive types claim polygons it does not have (PLYs found by tests/fuzz/mesh_fuzz.cpp).
  const aiScene* scene = importer.ReadFile(path.string(), 0);
  if (scene == nullptr || scene->mRootNode == nullptr)
    Fail(path, std::string("cannot read mesh: ") + importer.GetErrorString());
  CheckAssimpFaces(path, scene);
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate);
  if (scene == nullptr || scene->mRootNode == nullptr)
    Fail(path, std::string("cannot read mesh: ") + importer.GetErrorString());
  Mesh out;
  AddAssimpNode(scene, scene->mRootNode, aiMatrix4x4(), out, path);
  return out;
}

}  // namespace

bool IsMeshFile(const std::filesystem::path& path) {
  const std::string ext = Lower(path.extension().string());
  return ext == ".gltf" || ext == ".glb" || ext == ".ply" || ext == ".obj" || ext == ".stl" || ext == ".off";
}

Mesh ReadMesh(const std::filesystem::path& path, MeshFileStats* stats_out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) Fail(path, "cannot read mesh: no such file");
  if (std::filesystem::file_size(path, ec) == 0) Fail(path, "cannot read mesh: the file is empty");
  const std::string ext = Lower(path.extension().string());
  MeshFileStats stats;
  Mesh mesh;
  if (ext == ".gltf" || ext == ".glb") {
    mesh = ReadGltf(path, stats);
  } else if (IsMeshFile(path)) {
    mesh = ReadAssimp(path);
  } else {
    Fail(path, "unknown mesh extension \"" + path.extension().string() + "\" (.gltf .glb .ply .obj .stl .off)");
  }
  static_cast<MeshStats&>(stats) = ValidateMesh(mesh, path.string());
  if (mesh.triangles.empty()) Fail(path, "the mesh has no (non-degenerate) triangles");
  if (stats_out) *stats_out = stats;
  return mesh;
}

}  // namespace vircam
