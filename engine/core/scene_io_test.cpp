// ReadScene (engine/core/scene_io.h) on tiny glTF files that the test writes by hand (JSON through
// nlohmann, a .bin buffer, a PNG through tinygltf's stb_image_write): the expected values are the
// ones written.
#include "engine/core/scene_io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

using nlohmann::json;

struct Bin {
  std::string bytes;
  json views = json::array(), accessors = json::array();
  // Appends floats (count elements of `type` with `comps` components), returns the accessor index.
  int Add(const std::vector<float>& v, const char* type, int comps) {
    return Push(v.data(), v.size() * 4, 5126, type, int(v.size()) / comps);
  }
  int AddIndices(const std::vector<uint32_t>& v) { return Push(v.data(), v.size() * 4, 5125, "SCALAR", int(v.size())); }
  int Push(const void* p, size_t n, int component, const char* type, int count) {
    views.push_back({{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", n}});
    bytes.append(static_cast<const char*>(p), n);
    accessors.push_back({{"bufferView", views.size() - 1}, {"componentType", component}, {"type", type}, {"count", count}});
    return int(accessors.size() - 1);
  }
};

// A textured quad (material 0, node translated by (0, 0, 5)), an untextured vertex-coloured
// triangle without a material (node rotated 90 degrees about y), a directional light on a node
// rotated 90 degrees about x, a point light on a child node (translation (1, 2, 3)) of a parent
// scaled by 2. Returns the glTF JSON; writes tex.png and scene.bin into `dir`.
json WriteTestScene(const std::filesystem::path& dir) {
  tinygltf::Image tex;
  tex.width = 4, tex.height = 2, tex.component = 3, tex.bits = 8;
  tex.pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  tex.mimeType = "image/png";
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (int k = 0; k < 3; ++k) tex.image.push_back(uint8_t(10 * x + 50 * y + 80 * k));
  const std::string base = dir.string(), file = "tex.png";
  std::string uri;
  tinygltf::FsCallbacks fs{&tinygltf::FileExists, &tinygltf::ExpandFilePath, &tinygltf::ReadWholeFile,
                           &tinygltf::WriteWholeFile, nullptr};
  if (!tinygltf::WriteImageData(&base, &file, &tex, false, &uri, &fs)) throw std::runtime_error("cannot write tex.png");
  Bin b;
  const int qp = b.Add({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, "VEC3", 3);
  const int quv = b.Add({0, 0, 1, 0, 1, 1, 0, 1}, "VEC2", 2);
  const int qi = b.AddIndices({0, 1, 2, 0, 2, 3});
  const int tp = b.Add({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  const int tc = b.Add({1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 0.5f}, "VEC4", 4);
  std::ofstream(dir / "scene.bin", std::ios::binary) << b.bytes;
  const double s = std::sqrt(0.5);
  json j = {
      {"asset", {{"version", "2.0"}}},
      {"extensionsUsed", {"KHR_lights_punctual"}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0, 1, 2, 3}}}}},
      {"nodes",
       {{{"mesh", 0}, {"translation", {0, 0, 5}}},
        {{"mesh", 1}, {"rotation", {0, s, 0, s}}},
        {{"rotation", {s, 0, 0, s}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}},
        {{"scale", {2, 2, 2}}, {"children", {4}}},
        {{"translation", {1, 2, 3}},
         {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}},
         {"extras", {{"casts_shadows", false}}}}}},
      {"meshes",
       {{{"primitives", {{{"attributes", {{"POSITION", qp}, {"TEXCOORD_0", quv}}}, {"indices", qi}, {"material", 0}}}}},
        {{"primitives", {{{"attributes", {{"POSITION", tp}, {"COLOR_0", tc}}}}}}}}},
      {"materials",
       {{{"name", "tiles"},
         {"pbrMetallicRoughness", {{"baseColorFactor", {0.5, 0.25, 1.0, 1.0}}, {"baseColorTexture", {{"index", 0}}}}},
         {"emissiveFactor", {0.1, 0.2, 0.3}}}}},
      {"textures", {{{"source", 0}}}},
      {"images", {{{"uri", "tex.png"}}}},
      {"buffers", {{{"uri", "scene.bin"}, {"byteLength", b.bytes.size()}}}},
      {"bufferViews", b.views},
      {"accessors", b.accessors},
  };
  j["extensions"]["KHR_lights_punctual"]["lights"] = json::array(
      {json{{"type", "directional"}, {"color", {1.0, 0.5, 0.25}}, {"intensity", 3.0}},
       json{{"type", "point"}, {"intensity", 40.0}, {"range", 12.0}}});
  return j;
}

void WriteJson(const std::filesystem::path& p, const json& j) { testing::WriteTextFile(p, j.dump(1)); }

TEST(ReadScene, GltfMaterialsTexturesColoursAndLights) {
  testing::TempDir dir;
  WriteJson(dir / "s.gltf", WriteTestScene(dir.path()));
  SceneFileStats stats;
  const Scene s = ReadScene(dir / "s.gltf", &stats);
  ASSERT_EQ(s.mesh.triangle_count(), 3u);
  ASSERT_EQ(s.materials.size(), 2u);  // "tiles" and the default one of the triangle
  EXPECT_EQ(s.materials[0].name, "tiles");
  EXPECT_TRUE(s.materials[0].base_color.isApprox(Eigen::Vector4f(0.5f, 0.25f, 1.f, 1.f)));
  EXPECT_TRUE(s.materials[0].emissive.isApprox(Eigen::Vector3f(0.1f, 0.2f, 0.3f)));
  EXPECT_EQ(s.materials[0].base_color_texture, 0);
  EXPECT_EQ(s.materials[1].base_color_texture, -1);
  EXPECT_TRUE(s.materials[1].base_color.isApprox(Eigen::Vector4f::Ones()));
  EXPECT_EQ(s.triangle_material, (std::vector<uint32_t>{0, 0, 1}));
  // The texture, decoded: the bytes written.
  ASSERT_EQ(s.textures.size(), 1u);
  const Image& t = s.textures[0].image;
  ASSERT_EQ(t.width, 4);
  ASSERT_EQ(t.height, 2);
  ASSERT_GE(t.channels, 3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(t.at<uint8_t>(x, y, k), 10 * x + 50 * y + 80 * k);
  // Node transforms: the quad moved to z = 5, the triangle's (1, 0, 0) turned to (0, 0, -1).
  EXPECT_TRUE(s.mesh.positions[2].isApprox(Eigen::Vector3f(1, 1, 5)));
  EXPECT_NEAR((s.mesh.positions[5] - Eigen::Vector3f(0, 0, -1)).norm(), 0.f, 1e-6f);
  // Attributes joined: the quad has uvs and white colours, the triangle uv 0 and its colours.
  ASSERT_EQ(s.mesh.uvs.size(), 7u);
  ASSERT_EQ(s.mesh.colors.size(), 7u);
  EXPECT_TRUE(s.mesh.uvs[2].isApprox(Eigen::Vector2f(1, 1)));
  EXPECT_TRUE(s.mesh.colors[0].isApprox(Eigen::Vector4f::Ones()));
  EXPECT_TRUE(s.mesh.colors[6].isApprox(Eigen::Vector4f(0, 0, 1, 0.5f)));
  // Lights: the directional one shines along its node's -z, rotated 90 degrees about x: (0, 1, 0)
  // ... -z = (0,0,-1) turned by +90 about x is (0, 1, 0); the point light at 2 * (1, 2, 3).
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].kind, Light::Kind::Directional);
  EXPECT_NEAR((s.lights[0].direction - Eigen::Vector3f(0, 1, 0)).norm(), 0.f, 1e-6f);
  EXPECT_FLOAT_EQ(s.lights[0].intensity, 3.f);
  EXPECT_TRUE(s.lights[0].color.isApprox(Eigen::Vector3f(1, 0.5f, 0.25f)));
  EXPECT_EQ(s.lights[1].kind, Light::Kind::Point);
  EXPECT_TRUE(s.lights[1].position.isApprox(Eigen::Vector3f(2, 4, 6)));
  EXPECT_FLOAT_EQ(s.lights[1].range, 12.f);
  EXPECT_TRUE(s.lights[0].casts_shadows);
  EXPECT_FALSE(s.lights[1].casts_shadows);  // the node's extras say so
  EXPECT_EQ(stats.triangles, 3u);
}

// A spot light on a node rotated 90 degrees about x and translated, under the parent scaled by 2: at
// 2 * the translation, its cone along the rotated -z = (0, 1, 0), the cone angles as written; the
// extension's default cone for an empty "spot"; a cone the spec forbids is an error.
TEST(ReadScene, SpotLightsKeepTheirConeAndDirection) {
  testing::TempDir dir;
  json j = WriteTestScene(dir.path());
  const double s = std::sqrt(0.5);
  j["nodes"][3]["children"] = {4, 5, 6};
  j["nodes"].push_back({{"translation", {1, 0, -1}}, {"rotation", {s, 0, 0, s}},
                        {"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}});
  j["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 3}}}}}});
  j["extensions"]["KHR_lights_punctual"]["lights"].push_back(
      {{"type", "spot"}, {"intensity", 25.0}, {"range", 8.0}, {"color", {0.2, 0.4, 0.6}},
       {"spot", {{"innerConeAngle", 0.3}, {"outerConeAngle", 0.7}}}});
  // The spec's defaults apply to an empty "spot" (tinygltf refuses a spot light without one).
  j["extensions"]["KHR_lights_punctual"]["lights"].push_back({{"type", "spot"}, {"spot", json::object()}});
  WriteJson(dir / "spot.gltf", j);
  const Scene sc = ReadScene(dir / "spot.gltf");
  ASSERT_EQ(sc.lights.size(), 4u);
  const Light& l = sc.lights[2];
  EXPECT_EQ(l.kind, Light::Kind::Spot);
  EXPECT_TRUE(l.position.isApprox(Eigen::Vector3f(2, 0, -2)));
  EXPECT_NEAR((l.direction - Eigen::Vector3f(0, 1, 0)).norm(), 0.f, 1e-6f);
  EXPECT_FLOAT_EQ(l.inner_cone, 0.3f);
  EXPECT_FLOAT_EQ(l.outer_cone, 0.7f);
  EXPECT_FLOAT_EQ(l.intensity, 25.f);
  EXPECT_FLOAT_EQ(l.range, 8.f);
  EXPECT_TRUE(l.color.isApprox(Eigen::Vector3f(0.2f, 0.4f, 0.6f)));
  const Light& d = sc.lights[3];  // KHR_lights_punctual's defaults: inner 0, outer pi/4, along -z
  EXPECT_EQ(d.kind, Light::Kind::Spot);
  EXPECT_FLOAT_EQ(d.inner_cone, 0.f);
  EXPECT_FLOAT_EQ(d.outer_cone, float(M_PI / 4));
  EXPECT_NEAR((d.direction - Eigen::Vector3f(0, 0, -1)).norm(), 0.f, 1e-6f);
  j["extensions"]["KHR_lights_punctual"]["lights"][2]["spot"]["innerConeAngle"] = 0.9;
  WriteJson(dir / "bad_spot.gltf", j);
  try {
    ReadScene(dir / "bad_spot.gltf");
    ADD_FAILURE() << "no error for inner > outer";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad_spot.gltf"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("innerConeAngle"), std::string::npos) << e.what();
  }
}

// vircam's area light in a node's extras: centred at the node's origin, its normal the node's -z,
// width / height along its x / y times the node's scale; defaults; a bad block is named.
TEST(ReadScene, AreaLightsFromNodeExtras) {
  testing::TempDir dir;
  json j = WriteTestScene(dir.path());
  const double s = std::sqrt(0.5);
  j["nodes"][3]["children"] = {4, 5, 6};  // under the parent scaled by 2
  j["nodes"].push_back({{"translation", {0, 1, 0}}, {"rotation", {s, 0, 0, s}},
                        {"extras", {{"vircam_area_light", {{"width", 1.5}, {"height", 0.5}, {"radiance", 4.0},
                                                           {"samples", 6}, {"color", {1.0, 0.5, 0.25}}}},
                                    {"casts_shadows", false}}}});
  // (tinygltf drops an empty object, so the block names one key: its default colour.)
  j["nodes"].push_back({{"extras", {{"vircam_area_light", {{"color", {1.0, 1.0, 1.0}}}}}}});
  WriteJson(dir / "area.gltf", j);
  const Scene sc = ReadScene(dir / "area.gltf");
  ASSERT_EQ(sc.lights.size(), 4u);
  const Light& a = sc.lights[2];
  EXPECT_EQ(a.kind, Light::Kind::Area);
  EXPECT_TRUE(a.position.isApprox(Eigen::Vector3f(0, 2, 0)));
  EXPECT_NEAR((a.direction - Eigen::Vector3f(0, 1, 0)).norm(), 0.f, 1e-6f);  // -z turned 90 degrees about x
  EXPECT_NEAR((a.right - Eigen::Vector3f(1, 0, 0)).norm(), 0.f, 1e-6f);
  EXPECT_FLOAT_EQ(a.width, 3.f);
  EXPECT_FLOAT_EQ(a.height, 1.f);
  EXPECT_FLOAT_EQ(a.intensity, 4.f);
  EXPECT_EQ(a.samples, 6);
  EXPECT_TRUE(a.color.isApprox(Eigen::Vector3f(1, 0.5f, 0.25f)));
  EXPECT_FALSE(a.casts_shadows);
  const Light& d = sc.lights[3];  // defaults: 1 x 1 (x 2, the parent's scale), radiance 1, 4 x 4 samples
  EXPECT_EQ(d.kind, Light::Kind::Area);
  EXPECT_FLOAT_EQ(d.width, 2.f);
  EXPECT_FLOAT_EQ(d.intensity, 1.f);
  EXPECT_EQ(d.samples, 4);
  EXPECT_TRUE(d.casts_shadows);
  j["nodes"][6]["extras"]["vircam_area_light"]["samples"] = 0;
  WriteJson(dir / "bad_area.gltf", j);
  try {
    ReadScene(dir / "bad_area.gltf");
    ADD_FAILURE() << "no error for samples 0";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad_area.gltf"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("samples"), std::string::npos) << e.what();
  }
}

TEST(ReadScene, BadFilesGiveClearErrors) {
  testing::TempDir dir;
  auto expect_error = [&](const json& j, const std::string& needle) {
    WriteJson(dir / "bad.gltf", j);
    try {
      ReadScene(dir / "bad.gltf");
      ADD_FAILURE() << "no error for " << needle;
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad.gltf"), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  const json good = WriteTestScene(dir.path());
  json j = good;
  j["images"][0]["uri"] = "no_such_texture.png";
  expect_error(j, "no_such_texture.png");
  j = good;
  j["meshes"][0]["primitives"][0]["material"] = 7;
  expect_error(j, "material 7");
  j = good;
  j["nodes"][2]["extensions"]["KHR_lights_punctual"]["light"] = 9;
  expect_error(j, "light 9");
  j = good;
  j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = 4;
  expect_error(j, "texture 4");
  EXPECT_THROW(ReadScene(dir / "missing.gltf"), std::runtime_error);
}

// --- Untrusted files (docs/formats.md, "Untrusted files") --------------------------------------

std::string Base64(const std::string& bytes) {  // RFC 4648, with padding
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 2]));
    const size_t left = bytes.size() - i;
    out += abc[(v >> 18) & 63];
    out += abc[(v >> 12) & 63];
    out += left > 1 ? abc[(v >> 6) & 63] : '=';
    out += left > 2 ? abc[v & 63] : '=';
  }
  return out;
}

// ReadScene's (or ReadMesh's) error, "" if it read the file.
std::string ReadError(const std::filesystem::path& p, bool mesh_only = false) {
  try {
    if (mesh_only) ReadMesh(p);
    else ReadScene(p);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(ReadScene, Base64OfTheTestMatchesTheRfc) {  // the encoder the data: URI tests rely on
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
}

TEST(ReadScene, UrisThatLeaveTheSceneFolderAreRefused) {
  testing::TempDir dir;
  const std::filesystem::path scene_dir = dir / "scene";
  std::filesystem::create_directories(scene_dir / "sub");
  const json good = WriteTestScene(scene_dir);
  // Real files outside, so only the rule (not a missing file) can stop the reads.
  std::filesystem::copy_file(scene_dir / "scene.bin", dir / "outside.bin");
  std::filesystem::copy_file(scene_dir / "tex.png", dir / "outside.png");
  std::filesystem::copy_file(scene_dir / "scene.bin", scene_dir / "sub" / "inside.bin");
  std::filesystem::create_symlink("../outside.bin", scene_dir / "link_out.bin");
  std::filesystem::create_symlink("scene.bin", scene_dir / "link_in.bin");
  const auto gltf = scene_dir / "s.gltf";
  struct Case {
    const char* section;
    std::string uri;      // as the JSON holds it
    std::string reason;
  };
  const std::vector<Case> refused = {
      {"buffers", "../outside.bin", "leaves the scene's folder"},
      {"buffers", "sub/../../outside.bin", "leaves the scene's folder"},
      {"buffers", (dir / "outside.bin").string(), "is an absolute path"},
      {"buffers", "%2e%2e/outside.bin", "leaves the scene's folder"},  // tinygltf url-decodes
      {"buffers", "link_out.bin", "leads through a link to " + (dir / "outside.bin").string()},
      {"images", "../outside.png", "leaves the scene's folder"},
      {"images", (dir / "outside.png").string(), "is an absolute path"},
  };
  for (const Case& c : refused) {
    json j = good;
    j[c.section][0]["uri"] = c.uri;
    WriteJson(gltf, j);
    for (bool mesh_only : {false, true}) {
      const std::string msg = ReadError(gltf, mesh_only);
      EXPECT_EQ(msg.rfind(gltf.string() + ": refused: ", 0), 0u) << msg;
      EXPECT_NE(msg.find(std::string(c.section) == "buffers" ? "buffer URI '" + c.uri + "' " : "image URI '" + c.uri + "' "),
                std::string::npos) << msg;
      EXPECT_NE(msg.find(c.reason), std::string::npos) << msg;
    }
  }
  // A JSON escape does not hide a path ("..\/" is "../").
  json j = good;
  j["buffers"][0]["uri"] = "ESCAPED";
  std::string text = j.dump(1);
  text.replace(text.find("ESCAPED"), 7, "..\\/outside.bin");
  testing::WriteTextFile(gltf, text);
  EXPECT_NE(ReadError(gltf).find("buffer URI '../outside.bin' leaves the scene's folder"), std::string::npos) << ReadError(gltf);
  // A pipe inside the folder is not read (it could block forever): an error naming it.
  ASSERT_EQ(::mkfifo((scene_dir / "pipe.bin").c_str(), 0600), 0);
  j = good;
  j["buffers"][0]["uri"] = "pipe.bin";
  WriteJson(gltf, j);
  EXPECT_NE(ReadError(gltf).find("pipe.bin"), std::string::npos) << ReadError(gltf);
  // Inside is fine: a subfolder, a link that stays in the folder.
  for (const char* uri : {"sub/inside.bin", "link_in.bin", "sub/../scene.bin"}) {
    j = good;
    j["buffers"][0]["uri"] = uri;
    WriteJson(gltf, j);
    EXPECT_EQ(ReadError(gltf), "") << uri;
  }
}

TEST(ReadScene, DataUrisOverTheLimitAreRefused) {
  testing::TempDir dir;
  json j = WriteTestScene(dir.path());
  const std::string uri = "data:application/octet-stream;base64," + Base64(testing::ReadTextFile(dir / "scene.bin"));
  j["buffers"][0]["uri"] = uri;
  WriteJson(dir / "s.gltf", j);
  const Scene embedded = ReadScene(dir / "s.gltf");  // under the default limit: read as the file was
  EXPECT_EQ(embedded.mesh.triangle_count(), 3u);
  auto with_limit = [&](size_t limit) {
    return testing::ErrorUnderMemoryLimit(size_t(1) << 30, [&] {
      ::setenv("VIRCAM_MAX_DATA_URI_BYTES", std::to_string(limit).c_str(), 1);
      ReadScene(dir / "s.gltf");
    });
  };
  EXPECT_EQ(with_limit(uri.size()), std::nullopt);
  const std::optional<std::string> over = with_limit(uri.size() - 1);
  ASSERT_TRUE(over.has_value());
  EXPECT_EQ(over->rfind((dir / "s.gltf").string() + ": refused: buffer URI 'data:application/octet-stream;base64,", 0), 0u) << *over;
  EXPECT_NE(over->find("is " + std::to_string(uri.size()) + " bytes, over the limit of " + std::to_string(uri.size() - 1) +
                       " (VIRCAM_MAX_DATA_URI_BYTES raises it)"),
            std::string::npos) << *over;
  // A huge one (16 MiB of base64) at a 1 MiB limit: refused from the text, with little memory.
  std::string huge = "data:application/octet-stream;base64,";
  huge.append(size_t(16) << 20, 'A');
  j["buffers"][0]["uri"] = huge;
  j["buffers"][0]["byteLength"] = size_t(12) << 20;
  WriteJson(dir / "s.gltf", j);
  huge.clear();
  j = json();
  const std::optional<std::string> refused = testing::ErrorUnderMemoryLimit(size_t(64) << 20, [&] {
    ::setenv("VIRCAM_MAX_DATA_URI_BYTES", "1048576", 1);
    ReadScene(dir / "s.gltf");
  });
  ASSERT_TRUE(refused.has_value());
  EXPECT_NE(refused->find("bytes, over the limit of 1048576"), std::string::npos) << *refused;
}

TEST(ReadScene, TextureWithAHugeHeaderIsRefusedBeforeDecoding) {
  testing::TempDir dir;
  json j = WriteTestScene(dir.path());
  // 20000 x 15000 RGB would pass stb_image's own header check (at most 2^30 bytes); 100000 x 100000
  // would not, with a vague reason. Both are refused by the pixel limit before any pixel is
  // allocated: the child has 256 MiB to spare, the claims need 0.9 and 30 GB.
  for (const auto& [w, h, pixels] : {std::tuple{20000u, 15000u, "300000000"}, {100000u, 100000u, "10000000000"}}) {
    const std::string why = "'s header claims " + std::to_string(w) + " x " + std::to_string(h) + " = " + pixels +
                            " pixels, over the limit of 268435456 (VIRCAM_MAX_IMAGE_PIXELS raises it)";
    const std::string png = testing::PngClaimingSize(w, h);
    testing::WriteTextFile(dir / "huge.png", png);
    for (const std::string& uri : {std::string("huge.png"), "data:image/png;base64," + Base64(png)}) {
      j["images"][0]["uri"] = uri;
      WriteJson(dir / "s.gltf", j);
      const std::optional<std::string> msg =
          testing::ErrorUnderMemoryLimit(size_t(256) << 20, [&] { ReadScene(dir / "s.gltf"); });
      ASSERT_TRUE(msg.has_value());
      EXPECT_EQ(msg->rfind((dir / "s.gltf").string() + ": refused: ", 0), 0u) << *msg;
      const std::string name = uri == "huge.png" ? "image 0 ('huge.png')" : "image 0";
      EXPECT_NE(msg->find(name + why), std::string::npos) << *msg;
    }
  }
}

TEST(ReadScene, OtherFormatsGetOneDefaultMaterial) {
  testing::TempDir dir;
  testing::WriteTextFile(dir / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n");
  const Scene s = ReadScene(dir / "t.obj");
  EXPECT_EQ(s.mesh.triangle_count(), 2u);
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.triangle_material, (std::vector<uint32_t>{0, 0}));
  EXPECT_TRUE(s.textures.empty());
  EXPECT_TRUE(s.lights.empty());
}

}  // namespace
}  // namespace vircam
