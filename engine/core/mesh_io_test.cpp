#include "engine/core/mesh_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <string>

#include <Eigen/Geometry>
#include <tiny_gltf.h>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::TempDir;
using testing::WriteTextFile;

// A tetrahedron: 4 vertices, 4 triangles.
Mesh Tetra() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

void WritePly(const std::filesystem::path& path, const Mesh& m, bool binary) {
  std::ofstream f(path, std::ios::binary);
  f << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment written by a vircam test\n"
    << "element vertex " << m.positions.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
    << "element face " << m.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : m.positions) {
    if (binary) {
      f.write(reinterpret_cast<const char*>(p.data()), 12);
    } else {
      f.precision(9);
      f << p.x() << " " << p.y() << " " << p.z() << "\n";
    }
  }
  for (const auto& t : m.triangles) {
    if (binary) {
      const unsigned char three = 3;
      f.write(reinterpret_cast<const char*>(&three), 1);
      for (uint32_t v : t) {
        const int32_t i = int32_t(v);
        f.write(reinterpret_cast<const char*>(&i), 4);
      }
    } else {
      f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
    }
  }
}

// The set of triangles as sorted vertex-position triples: readers may renumber vertices.
std::vector<std::array<float, 9>> Soup(const Mesh& m) {
  std::vector<std::array<float, 9>> s;
  for (const auto& t : m.triangles) {
    std::array<std::array<float, 3>, 3> v;
    for (int k = 0; k < 3; ++k) v[k] = {m.positions[t[k]].x(), m.positions[t[k]].y(), m.positions[t[k]].z()};
    // Rotate so the smallest vertex comes first (keeps the winding).
    int lo = int(std::min_element(v.begin(), v.end()) - v.begin());
    std::array<float, 9> e;
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) e[k * 3 + c] = v[(lo + k) % 3][c];
    s.push_back(e);
  }
  std::sort(s.begin(), s.end());
  return s;
}

TEST(MeshIo, PlyAsciiAndBinaryReadTheSame) {
  TempDir dir;
  const Mesh ref = Tetra();
  WritePly(dir / "a.ply", ref, false);
  WritePly(dir / "b.ply", ref, true);
  MeshFileStats sa, sb;
  const Mesh a = ReadMesh(dir / "a.ply", &sa);
  const Mesh b = ReadMesh(dir / "b.ply", &sb);
  EXPECT_EQ(Soup(a), Soup(ref));
  EXPECT_EQ(Soup(b), Soup(ref));
  EXPECT_EQ(sa.triangles, 4u);
  EXPECT_EQ(sb.vertices, 4u);  // PLY's indexed vertices kept
  EXPECT_FLOAT_EQ(sb.bounds_max.z(), 3.f);
}

TEST(MeshIo, ObjQuadsAreTriangulated) {
  TempDir dir;
  WriteTextFile(dir / "q.obj", "# unit quad and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
                               "f 1 2 3 4\nf 1 2 5\n");
  const Mesh m = ReadMesh(dir / "q.obj");
  ASSERT_EQ(m.triangle_count(), 3u);
  double area = 0;
  for (const auto& t : m.triangles)
    area += 0.5 * (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).norm();
  EXPECT_NEAR(area, 1.0 + 0.5, 1e-6);
}

// A glTF with a parent node (translation) and a child (rotation + scale) holding a triangle,
// written by tinygltf itself; .gltf (buffer embedded) and .glb.
void WriteGltf(const std::filesystem::path& path, bool glb) {
  tinygltf::Model model;
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t idx[3] = {0, 1, 2};
  tinygltf::Buffer buf;
  buf.data.resize(sizeof pos + sizeof idx + 2);
  std::memcpy(buf.data.data(), pos, sizeof pos);
  std::memcpy(buf.data.data() + sizeof pos, idx, sizeof idx);
  model.buffers.push_back(buf);
  tinygltf::BufferView vp, vi;
  vp.buffer = 0, vp.byteOffset = 0, vp.byteLength = sizeof pos, vp.target = TINYGLTF_TARGET_ARRAY_BUFFER;
  vi.buffer = 0, vi.byteOffset = sizeof pos, vi.byteLength = sizeof idx, vi.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
  model.bufferViews = {vp, vi};
  tinygltf::Accessor ap, ai;
  ap.bufferView = 0, ap.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT, ap.count = 3, ap.type = TINYGLTF_TYPE_VEC3;
  ap.minValues = {0, 0, 0}, ap.maxValues = {1, 1, 0};
  ai.bufferView = 1, ai.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, ai.count = 3, ai.type = TINYGLTF_TYPE_SCALAR;
  model.accessors = {ap, ai};
  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = 0;
  prim.indices = 1;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.primitives.push_back(prim);
  model.meshes.push_back(mesh);
  tinygltf::Node parent, child;
  parent.translation = {10, 20, 30};
  parent.children = {1};
  child.mesh = 0;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.5, Eigen::Vector3d(0, 0, 1)));
  child.rotation = {q.x(), q.y(), q.z(), q.w()};
  child.scale = {2, 2, 2};
  model.nodes = {parent, child};
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  model.asset.version = "2.0";
  tinygltf::TinyGLTF writer;
  ASSERT_TRUE(writer.WriteGltfSceneToFile(&model, path.string(), true, true, false, glb));
}

TEST(MeshIo, GltfNodeTransformsApplied) {
  TempDir dir;
  for (const char* name : {"t.gltf", "t.glb"}) {
    WriteGltf(dir / name, std::string(name).ends_with(".glb"));
    const Mesh m = ReadMesh(dir / name);
    ASSERT_EQ(m.triangle_count(), 1u) << name;
    // world_from_child = T(10,20,30) * R(z, 0.5) * S(2), computed here independently.
    const Eigen::Affine3d w = Eigen::Translation3d(10, 20, 30) * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                              Eigen::Scaling(2.0);
    const Eigen::Vector3d src[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d want = w * src[k];
      EXPECT_LT((m.positions[m.triangles[0][k]].cast<double>() - want).norm(), 1e-5) << name << " vertex " << k;
    }
  }
}

TEST(MeshIo, NonFiniteVertexIsAnErrorNamingTheFile) {
  TempDir dir;
  Mesh m = Tetra();
  m.positions[2].y() = std::numeric_limits<float>::quiet_NaN();
  WritePly(dir / "nan.ply", m, true);
  try {
    ReadMesh(dir / "nan.ply");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nan.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
  }
}

// ReadMesh(path) throws a runtime_error whose message holds `expected`.
void ExpectReadError(const std::filesystem::path& path, const std::string& expected) {
  try {
    ReadMesh(path);
    ADD_FAILURE() << path << ": no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

TEST(MeshIo, BadFilesAreClearErrors) {
  TempDir dir;
  WriteTextFile(dir / "junk.ply", "this is not a ply file\n");
  WriteTextFile(dir / "empty.obj", "");
  WriteTextFile(dir / "m.xyz", "1 2 3\n");
  WriteTextFile(dir / "bad.glb", "glTF garbage");
  for (const char* name : {"junk.ply", "empty.obj", "m.xyz", "bad.glb", "missing.gltf"}) ExpectReadError(dir / name, name);
}

// Found by tests/fuzz/mesh_fuzz.cpp: assimp loops for ever on a PLY header without end_header, and
// its triangulation reads past the vertices for a polygon with an index out of range.
TEST(MeshIo, PlyAssimpWouldHangOrOverreadOnAreErrors) {
  TempDir dir;
  WriteTextFile(dir / "cut.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n");
  WriteTextFile(dir / "quad.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2 900000\n");
  for (const char* name : {"cut.ply", "quad.ply"}) ExpectReadError(dir / name, std::string(name) + ": cannot read mesh: ");
}

// Found by tests/fuzz/mesh_fuzz.cpp: assimp allocates the counts an OFF header claims before reading
// them (45 GB for 41 bytes). A real OFF file reads; counts its numbers cannot hold are an error.
TEST(MeshIo, OffCountsAreCheckedAgainstTheFile) {
  TempDir dir;
  const std::string body = "4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  WriteTextFile(dir / "tetra.off", "OFF\n# a comment\n" + body);
  const Mesh m = ReadMesh(dir / "tetra.off");
  EXPECT_EQ(m.triangle_count(), 4u);
  EXPECT_EQ(m.vertex_count(), 4u);
  WriteTextFile(dir / "huge.off", "OFF\n3 1999999990 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  WriteTextFile(dir / "short.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n3 0 2 1\n");
  WriteTextFile(dir / "empty.off", "OFF\n");
  ExpectReadError(dir / "huge.off", "huge.off: cannot read mesh: the OFF header claims 3 vertices and 1999999990 faces, "
                                    "but the file ends after 0 of its 1999999990 faces");
  ExpectReadError(dir / "short.off", "short.off: cannot read mesh: the OFF header claims 4 vertices and 4 faces, "
                                     "but the file ends after 0 of its 4 faces");
  ExpectReadError(dir / "empty.off", "empty.off: cannot read mesh: the OFF header has no vertex count");
}

// Found by tests/fuzz/mesh_fuzz.cpp (tests/fuzz/regressions/mesh/off_face_line_without_its_count):
// a face line that does not start with its vertex count crashed assimp inside ReadFile. The lines
// are checked first, as assimp reads them: each one named with its line number. A file with
// vertex colours and a face colour, a quad, and the counts on the header's line still read.
TEST(MeshIo, OffLinesAreCheckedBeforeAssimpReadsThem) {
  TempDir dir;
  WriteTextFile(dir / "coff.off", "COFF 4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n"
                                  "4 0 1 2 3 200 10 10\n3 0 2 1\n");
  EXPECT_EQ(ReadMesh(dir / "coff.off").triangle_count(), 3u);
  const struct {
    const char* name;
    std::string text, error;
  } bad[] = {
      {"fuzz.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 0 0 0\nv 1 0 0\nv 0 1 0\nttle_endian 1.00 1 7\n",
       "OFF line 6: face 0 must start with its vertex count, 1 to 9 (\"v\")"},
      {"zero.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1 2\n", "OFF line 6: face 0 must start with its vertex count"},
      {"index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "OFF line 6: face 0: \"3\" is not a vertex index below 3"},
      {"few.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "OFF line 6: face 0 has fewer than its 3 vertex indices"},
      {"vertex.off", "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n1 2 3\n", "OFF line 4: vertex 1 needs 3 numbers"},
  };
  for (const auto& b : bad) {
    WriteTextFile(dir / b.name, b.text);
    ExpectReadError(dir / b.name, std::string(b.name) + ": cannot read mesh: " + b.error);
  }
}

// Found by tests/fuzz/mesh_fuzz.cpp (tests/fuzz/regressions/mesh/ply_vertex_element_twice): assimp
// wrote past its vertex array for a PLY header that declares the vertex element twice.
// Found by tests/fuzz/mesh_fuzz.cpp (tests/fuzz/regressions/mesh/ply_end_header_line_with_more):
// a binary PLY whose header ends in "end_header*" crashed assimp (SEGV), which does not take that
// line for the end. The line must be end_header alone (spaces and a CR may follow).
TEST(MeshIo, PlyEndHeaderLineHoldsNothingElse) {
  TempDir dir;
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  WriteTextFile(dir / "ok.ply", header + "end_header \r\n" + body);
  EXPECT_EQ(ReadMesh(dir / "ok.ply").triangle_count(), 1u);
  WriteTextFile(dir / "star.ply", header + "end_header*\n" + body);
  ExpectReadError(dir / "star.ply", "star.ply: cannot read mesh: the PLY header's end_header line holds more than end_header");
  // tests/fuzz/regressions/mesh/ply_end_header_without_line_break_*: with end_header as its last
  // bytes, some files made assimp's line reader spin for ever (a line of 11 bytes before end_header
  // does, tests/fuzz/assimp_alone.cpp; this test checks that vircam refuses them all).
  for (const char* end : {"end_header", "end_header  ", "end_header\r"}) {
    WriteTextFile(dir / "last.ply", "ply\nformat ascii 1.0\naaaaaaaaaaa\n" + std::string(end));
    ExpectReadError(dir / "last.ply", "last.ply: cannot read mesh: the PLY header's end_header line does not end with a line break");
  }
}

// Found by tests/fuzz/mesh_fuzz.cpp (tests/fuzz/regressions/mesh/ply_face_count_past_the_body):
// assimp walked "element face 46666666666666" instance by instance past the end of the file, for
// hours. A count must fit in the bytes after the header: 1 per ASCII property, each property's size
// in binary. Files that are exactly full still read.
TEST(MeshIo, PlyElementCountsMustFitTheBody) {
  TempDir dir;
  const Mesh tetra = Tetra();
  WritePly(dir / "ascii.ply", tetra, false);
  WritePly(dir / "binary.ply", tetra, true);
  EXPECT_EQ(ReadMesh(dir / "ascii.ply").triangle_count(), 4u);
  EXPECT_EQ(ReadMesh(dir / "binary.ply").triangle_count(), 4u);
  // Binary: 100 bytes, 4 vertices of 12 and 4 faces of 13; a face needs at least its list's 1-byte
  // count, so 8 vertices (96 + 4) pass this check, 9 do not.
  std::ifstream in(dir / "binary.ply", std::ios::binary);
  std::string binary((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  binary.replace(binary.find("element vertex 4"), 16, "element vertex 9");
  WriteTextFile(dir / "binary9.ply", binary);
  ExpectReadError(dir / "binary9.ply",
                  "binary9.ply: cannot read mesh: the PLY header's element \"vertex\" counts 9 instances, more than the "
                  "100 bytes after its header hold");
  // The fuzzer's case: a face count past what the body holds, here with no property after it.
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  WriteTextFile(dir / "faces.ply", head + "element face 46666666666666\nend_header\n" + body);
  ExpectReadError(dir / "faces.ply", "faces.ply: cannot read mesh: the PLY header's element \"face\" counts 46666666666666 "
                                     "instances, more than the 26 bytes after its header hold");
  WriteTextFile(dir / "huge.ply", head + "element face 99999999999999999999999\nproperty list uchar int vertex_indices\n"
                                         "end_header\n" + body);
  ExpectReadError(dir / "huge.ply", "counts 99999999999999999999999 instances");
  // An element line holds its name and count only, so that the count checked is the one assimp reads.
  for (const char* element : {"element face", "element face 1 2", "element face 4x", "element face -1"}) {
    WriteTextFile(dir / "line.ply", head + element + "\n3999999 0\nproperty list uchar int vertex_indices\nend_header\n" + body);
    ExpectReadError(dir / "line.ply", "line.ply: cannot read mesh: PLY header line 7: an element line holds \"element\", a name "
                                      "and a count, not \"" + std::string(element) + "\"");
  }
  // ASCII counts one byte per property: 3 vertices of 3 bytes leave 17 of the 26 for faces of 1.
  WriteTextFile(dir / "fits.ply", head + "element face 1\nproperty list uchar int vertex_indices\nend_header\n" + body);
  EXPECT_EQ(ReadMesh(dir / "fits.ply").triangle_count(), 1u);
  WriteTextFile(dir / "eighteen.ply", head + "element face 18\nproperty list uchar int vertex_indices\nend_header\n" + body);
  ExpectReadError(dir / "eighteen.ply", "eighteen.ply: cannot read mesh: the PLY header's element \"face\" counts 18 instances, more "
                                    "than the 26 bytes after its header hold");
}

// Found by tests/fuzz/mesh_fuzz.cpp (tests/fuzz/regressions/mesh/ply_nul_in_the_format_line): a
// NUL after "format ascii" hid the format from vircam's checks, not from assimp, which then leaked
// on the body's "0x". A header holds no control bytes but spaces, tabs and line ends.
TEST(MeshIo, PlyHeaderIsText) {
  TempDir dir;
  const std::string rest = "element vertex 4\nproperty float x\nend_header\n0x\nl\r\n3\n";
  WriteTextFile(dir / "nul.ply", std::string("ply\nformat ascii\0", 18) + rest);
  ExpectReadError(dir / "nul.ply", "nul.ply: cannot read mesh: the PLY header holds a control byte (0) at byte 16");
  WriteTextFile(dir / "bell.ply", "ply\nformat ascii 1.0\ncomment \a\n" + rest);
  ExpectReadError(dir / "bell.ply", "bell.ply: cannot read mesh: the PLY header holds a control byte (7) at byte 29");
  WriteTextFile(dir / "tab.ply", "ply\r\nformat\tascii 1.0\r\n" + rest);
  ExpectReadError(dir / "tab.ply", "tab.ply: cannot read mesh: PLY line 6: \"0x\" is not a number");
}

TEST(MeshIo, PlyElementDeclaredTwiceIsAnError) {
  TempDir dir;
  WriteTextFile(dir / "twice.ply",
                "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nelement vertex 4\nproperty float x\nproperty float y\n"
                "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n");
  ExpectReadError(dir / "twice.ply", "twice.ply: cannot read mesh: the PLY header declares the element \"vertex\" twice");
}

// Found by tests/fuzz/mesh_fuzz.cpp (tests/fuzz/regressions/mesh/ply_vertex_value_not_a_number):
// assimp leaked the mesh it was filling when a value after the first vertex did not parse. An
// ASCII body's tokens must be numbers; signs, exponents, nan and CRLF line ends still read.
TEST(MeshIo, PlyAsciiBodyHoldsNumbersOnly) {
  TempDir dir;
  const std::string header =
      "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
  WriteTextFile(dir / "ok.ply", header + "0 0 0\n1.5e0 -0 0\n0 1 .5\r\n0 0 1\n3 0 1 2\n3 0 2 3\n");
  EXPECT_EQ(ReadMesh(dir / "ok.ply").triangle_count(), 2u);
  const struct {
    const char* name;
    std::string body, error;
  } bad[] = {
      {"minus.ply", "0 0 0\n1 0 0\n0 1 -\n0 0 1\n3 0 1 2\n3 0 2 3\n", "PLY line 13: \"-\" is not a number"},
      {"exp.ply", "0 0 0\n1 0 0\n0 1 0\n0 0 1e\n3 0 1 2\n3 0 2 3\n", "PLY line 14: \"1e\" is not a number"},
      {"plus.ply", "0 0 0\n+1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 3\n", "PLY line 12: \"+1\" is not a number"},
      {"face.ply", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 x\n", "PLY line 16: \"x\" is not a number"},
  };
  for (const auto& b : bad) {
    WriteTextFile(dir / b.name, header + b.body);
    ExpectReadError(dir / b.name, std::string(b.name) + ": cannot read mesh: " + b.error);
  }
}

// Found by tests/fuzz/mesh_fuzz.cpp (tests/fuzz/regressions/mesh/obj_relative_index_before_the_first_vertex):
// `f -4 -1 -2 -3` after one vertex corrupted assimp's heap. OBJ indices are checked first: relative
// ones, slashes and texture coordinates / normals that exist still read.
TEST(MeshIo, ObjIndicesAreCheckedBeforeAssimpReadsThem) {
  TempDir dir;
  WriteTextFile(dir / "ok.obj", "v 0 0 0\nv 1 0 0 # a comment\nv 0 1 0 0.5 0.5 0.5\r\nvt 0 0\nvn 0 0 1e0\nvp 0.5\n"
                                "o thing\ng a b\nusemtl m\ns off\nf -3/1/1 -2//1 -1/-1/-1\nfo 1 2 3\n");
  EXPECT_EQ(ReadMesh(dir / "ok.obj").triangle_count(), 2u);
  // A material library that is missing, or a file, still reads (vircam reads no OBJ materials).
  WriteTextFile(dir / "m.mtl", "newmtl m\nKd 1 0 0\n");
  WriteTextFile(dir / "mtl.obj", "mtllib m.mtl\nmtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 \\\n0\nusemtl m\nf 1 2 3\n");
  EXPECT_EQ(ReadMesh(dir / "mtl.obj").triangle_count(), 1u);
  const struct {
    const char* name;
    std::string text, error;
  } bad[] = {
      {"fuzz.obj", "# tet\nv 0 0 0\nf -4 -1 -2 -3\n", "OBJ line 3: f index \"-4\" names no vertex (1 defined before the line)"},
      {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "OBJ line 4: f index \"0\" names no vertex (3 defined before the line)"},
      {"ahead.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", "OBJ line 3: f index \"3\" names no vertex (2 defined before the line)"},
      {"uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "OBJ line 4: f index \"1\" names no texture coordinate (0 defined"},
      {"junk.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 x\n", "OBJ line 4: l index \"x\" names no vertex"},
      // tests/fuzz/regressions/mesh/obj_v_line_of_one_number, reduced: assimp leaked its meshes after a short v line.
      {"short_v.obj", "v 0 0 0\nv 1\nf 1\ng b\nf 2\n", "OBJ line 2: v needs 3 numbers (x y z), not 1"},
      {"empty_vt.obj", "v 0 0 0\nvt\nf 1\n", "OBJ line 2: vt needs 1 number (u [v [w]]), not 0"},
      {"word_v.obj", "v 0 0 1property float\nf 1\n", "OBJ line 1: v value \"1property\" is not a number"},
      // tests/fuzz/regressions/mesh/obj_face_keyword_with_more, reduced: assimp reads "f2 3" as a
      // face (by its first letter) and leaked its meshes for the missing vertex it names.
      {"f2.obj", "v 0 0 0\nf 1\ng b\nf2 3\n", "OBJ line 4: \"f2\" is not an OBJ statement (assimp would read the line as a face)"},
      {"fx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nfx 1 2 9\n", "OBJ line 4: \"fx\" is not an OBJ statement (assimp would read the line as a face)"},
      {"lod.obj", "v 0 0 0\nlod 1\n", "OBJ line 2: \"lod\" is not an OBJ statement (assimp would read the line as a line)"},
      {"vx.obj", "v 0 0 0\nvx 1 0 0\n", "OBJ line 2: \"vx\" is not an OBJ statement (assimp would read the line as a vertex)"},
      {"fo.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nfo 1 2 4\n", "OBJ line 4: fo index \"4\" names no vertex (3 defined before the line)"},
      // Assimp joins a line ending in a backslash to the next: "f 1 2\\" + "3" is "f 1 23".
      {"joined.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\\\n3\n", "OBJ line 4: f index \"23\" names no vertex (3 defined"},
      {"joined_v.obj", "v 0 0 0 \\\r\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "OBJ line 1: v value \"v\" is not a number"},
      // tests/fuzz/regressions/mesh/obj_mtllib_names_a_folder, reduced: assimp leaked for a
      // material library that is a folder ("vEEEE/" up to a NUL byte).
      {"mtl_fuzz.obj", std::string("mtllib vEEEE/\0" "7\0", 16), "OBJ line 1: mtllib \"vEEEE/\" is a folder, not a material library"},
      {"mtl_dot.obj", "mtllib .\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "OBJ line 1: mtllib \".\" is a folder, not a material library"},
  };
  for (const auto& b : bad) {
    WriteTextFile(dir / b.name, b.text);
    ExpectReadError(dir / b.name, std::string(b.name) + ": cannot read mesh: " + b.error);
  }
}

TEST(Mesh, ValidateCountsDegenerateAndRejectsBadIndices) {
  Mesh m = Tetra();
  m.triangles.push_back({0, 0, 1});  // repeated index
  m.positions.push_back({2, 0, 0});
  m.triangles.push_back({0, 1, 4});  // collinear: zero area
  const MeshStats s = ValidateMesh(m, "test");
  EXPECT_EQ(s.degenerate_removed, 2u);
  EXPECT_EQ(s.triangles, 4u);
  EXPECT_EQ(m.triangle_count(), 4u);
  m.triangles.push_back({0, 1, 99});
  try {
    ValidateMesh(m, "where.ply");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("where.ply: triangle 4 uses vertex 99"), std::string::npos) << e.what();
  }
}

TEST(Mesh, ProceduralShapesAreClosed) {
  // Closed and consistently oriented: every directed edge appears once, and its reverse once.
  for (const Mesh& m : {MakeUvSphere({0, 0, 0}, 1, 6, 9), MakeBox({0, 0, 0}, {1, 2, 3}, 3)}) {
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (const auto& t : m.triangles)
      for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
    for (const auto& [e, n] : edges) {
      EXPECT_EQ(n, 1);
      EXPECT_EQ(edges.count({e.second, e.first}), 1u);
    }
  }
  const Mesh s = MakeUvSphere({1, 2, 3}, 2, 8, 16);
  for (const auto& p : s.positions) EXPECT_NEAR((p - Eigen::Vector3f(1, 2, 3)).norm(), 2.f, 1e-5f);
}

}  // namespace
}  // namespace vircam
