// glTF writing: what WriteSceneGltf writes reads back through the project's own mesh reader
// (engine/core/mesh_io.h) and through tinygltf's loader (a third party: materials, textures,
// lights) with the same geometry, materials, texture pixels and lights; and through ReadScene
// (engine/core/scene_io.h) as the same Scene: triangles with their vertex attributes and
// materials, materials, texture pixels, and every kind of light.
#include "host/synth/scene_gltf.h"

#include <set>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "engine/core/mesh_io.h"
#include "engine/core/scene_io.h"
#include "host/io/image_io.h"
#include "host/synth/scenes.h"
#include "tests/support/test_support.h"

namespace vircam::synth {
namespace {

namespace fs = std::filesystem;

bool NoImages(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

TEST(SceneGltf, RoundTripsGeometryMaterialsTexturesAndLights) {
  testing::TempDir dir;
  SynthScene s = MakeHall(5);
  s.scene.lights.push_back(s.night_lights[0]);
  s.scene.lights.back().casts_shadows = false;
  const fs::path path = dir / "hall.gltf";
  WriteSceneGltf(s.scene, path);

  // Geometry through ReadMesh: the same triangles (grouped by material) over the same positions.
  const Mesh back = ReadMesh(path);
  ASSERT_EQ(back.triangle_count(), s.scene.mesh.triangle_count());
  ASSERT_EQ(back.uvs.size(), back.vertex_count());
  std::multiset<std::array<float, 9>> want, got;
  auto key = [](const Mesh& m, size_t t) {
    std::array<float, 9> k{};
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 3; ++d) k[size_t(3 * c + d)] = m.positions[m.triangles[t][size_t(c)]][d];
    return k;
  };
  for (size_t t = 0; t < back.triangle_count(); ++t) {
    want.insert(key(s.scene.mesh, t));
    got.insert(key(back, t));
  }
  EXPECT_TRUE(want == got);

  // Materials, textures and lights through tinygltf's loader.
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(NoImages, nullptr);
  std::string err, warn;
  ASSERT_TRUE(loader.LoadASCIIFromFile(&model, &err, &warn, path.string())) << err;
  ASSERT_EQ(model.materials.size(), s.scene.materials.size());
  for (size_t i = 0; i < s.scene.materials.size(); ++i) {
    const Material& m = s.scene.materials[i];
    const auto& g = model.materials[i];
    EXPECT_EQ(g.name, m.name);
    for (int c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(float(g.pbrMetallicRoughness.baseColorFactor[size_t(c)]), m.base_color[c]);
    const int tex = g.pbrMetallicRoughness.baseColorTexture.index;
    if (m.base_color_texture < 0) {
      EXPECT_EQ(tex, -1);
      continue;
    }
    ASSERT_GE(tex, 0);
    const fs::path png = path.parent_path() / model.images[size_t(model.textures[size_t(tex)].source)].uri;
    const Image img = ReadImage(png);
    EXPECT_EQ(img.data, s.scene.textures[size_t(m.base_color_texture)].image.data) << png;
  }
  ASSERT_EQ(model.lights.size(), s.scene.lights.size());
  EXPECT_EQ(model.lights[0].type, "directional");
  EXPECT_EQ(model.lights[1].type, "point");
  EXPECT_DOUBLE_EQ(model.lights[1].intensity, s.scene.lights[1].intensity);
  EXPECT_DOUBLE_EQ(model.lights[1].range, s.scene.lights[1].range);
  // The directional light's node turns -z onto the sun's direction; the point light's node sits at it.
  const auto& sun_node = model.nodes[1];
  const Eigen::Quaterniond q(sun_node.rotation[3], sun_node.rotation[0], sun_node.rotation[1], sun_node.rotation[2]);
  EXPECT_LT((q * Eigen::Vector3d(0, 0, -1) - s.scene.lights[0].direction.cast<double>()).norm(), 1e-6);
  const auto& lamp_node = model.nodes[2];
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(float(lamp_node.translation[size_t(c)]), s.scene.lights[1].position[c]);
  EXPECT_TRUE(lamp_node.extras.Has("casts_shadows"));
  // No temp files left.
  for (const auto& e : fs::recursive_directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

// Every kind of light, with values that are not the defaults.
std::vector<Light> AllKindsOfLights(const SynthScene& s) {
  std::vector<Light> out = s.scene.lights;  // the sun
  Light lamp = s.night_lights[0];
  lamp.casts_shadows = false;
  out.push_back(lamp);
  Light spot;
  spot.kind = Light::Kind::Spot;
  spot.position = Eigen::Vector3f(3.f, 6.f, -2.f);
  spot.direction = Eigen::Vector3f(0.2f, -1.f, 0.3f).normalized();
  spot.inner_cone = 0.2f;
  spot.outer_cone = 0.55f;
  spot.intensity = 120.f;
  spot.range = 20.f;
  spot.color = Eigen::Vector3f(1.f, 0.7f, 0.4f);
  out.push_back(spot);
  Light area;
  area.kind = Light::Kind::Area;
  area.position = Eigen::Vector3f(-4.f, 9.5f, 1.f);
  area.direction = Eigen::Vector3f(0.1f, -1.f, 0.f).normalized();
  area.right = Eigen::Vector3f(0.f, 0.f, 1.f);
  area.width = 2.5f;
  area.height = 0.75f;
  area.intensity = 7.f;
  area.samples = 3;
  area.color = Eigen::Vector3f(0.9f, 0.95f, 1.f);
  out.push_back(area);
  return out;
}

TEST(SceneGltf, ReadSceneReadsBackTheSceneItWrote) {
  testing::TempDir dir;
  SynthScene s = MakeHall(5);
  s.scene.lights = AllKindsOfLights(s);
  s.scene.materials[1].emissive = Eigen::Vector3f(3.f, 2.f, 0.5f);  // > 1: KHR_materials_emissive_strength
  const fs::path path = dir / "hall.gltf";
  WriteSceneGltf(s.scene, path);
  SceneFileStats stats;
  const Scene back = ReadScene(path, &stats);
  const Scene& want = s.scene;

  // Triangles: the same corners with the same normals, uvs and colours, each with its material
  // (the writer groups triangles by material, so compare as multisets).
  ASSERT_EQ(back.mesh.triangle_count(), want.mesh.triangle_count());
  ASSERT_EQ(stats.degenerate_removed, 0u);
  EXPECT_EQ(back.mesh.normals.empty(), want.mesh.normals.empty());
  EXPECT_EQ(back.mesh.uvs.empty(), want.mesh.uvs.empty());
  EXPECT_EQ(back.mesh.colors.empty(), want.mesh.colors.empty());
  auto key = [](const Scene& sc, size_t t) {
    std::vector<float> k;
    for (uint32_t i : sc.mesh.triangles[t]) {
      for (int d = 0; d < 3; ++d) k.push_back(sc.mesh.positions[i][d]);
      if (!sc.mesh.normals.empty())
        for (int d = 0; d < 3; ++d) k.push_back(sc.mesh.normals[i][d]);
      if (!sc.mesh.uvs.empty())
        for (int d = 0; d < 2; ++d) k.push_back(sc.mesh.uvs[i][d]);
      if (!sc.mesh.colors.empty())
        for (int d = 0; d < 4; ++d) k.push_back(sc.mesh.colors[i][d]);
    }
    k.push_back(float(sc.triangle_material[t]));
    return k;
  };
  std::multiset<std::vector<float>> want_tris, got_tris;
  for (size_t t = 0; t < want.mesh.triangle_count(); ++t) {
    want_tris.insert(key(want, t));
    got_tris.insert(key(back, t));
  }
  EXPECT_TRUE(want_tris == got_tris);

  // Materials in order; textures by what each material samples (the reader numbers textures in
  // the order materials first use them).
  ASSERT_EQ(back.materials.size(), want.materials.size());
  ASSERT_EQ(back.textures.size(), want.textures.size());
  for (size_t i = 0; i < want.materials.size(); ++i) {
    const Material& a = want.materials[i];
    const Material& b = back.materials[i];
    EXPECT_EQ(b.name, a.name);
    EXPECT_TRUE(b.base_color.isApprox(a.base_color, 1e-6f)) << a.name;
    EXPECT_LT((b.emissive - a.emissive).norm(), 1e-6f * (1 + a.emissive.norm())) << a.name;
    ASSERT_EQ(b.base_color_texture < 0, a.base_color_texture < 0) << a.name;
    if (a.base_color_texture < 0) continue;
    const Image& ta = want.textures[size_t(a.base_color_texture)].image;
    const Image& tb = back.textures[size_t(b.base_color_texture)].image;
    EXPECT_EQ(tb.width, ta.width);
    EXPECT_EQ(tb.height, ta.height);
    EXPECT_EQ(tb.channels, ta.channels);
    EXPECT_EQ(tb.data, ta.data) << a.name;
  }

  // Lights in order, each kind with its own fields.
  ASSERT_EQ(back.lights.size(), want.lights.size());
  for (size_t i = 0; i < want.lights.size(); ++i) {
    const Light& a = want.lights[i];
    const Light& b = back.lights[i];
    SCOPED_TRACE("light " + std::to_string(i));
    EXPECT_EQ(b.kind, a.kind);
    EXPECT_TRUE(b.color.isApprox(a.color, 1e-6f));
    EXPECT_FLOAT_EQ(b.intensity, a.intensity);
    EXPECT_EQ(b.casts_shadows, a.casts_shadows);
    if (a.kind != Light::Kind::Point) {
      EXPECT_LT((b.direction - a.direction.normalized()).norm(), 1e-6f);
    }
    if (a.kind != Light::Kind::Directional) {
      EXPECT_LT((b.position - a.position).norm(), 1e-5f);
    }
    if (a.kind == Light::Kind::Point || a.kind == Light::Kind::Spot) {
      EXPECT_FLOAT_EQ(b.range, a.range);
    }
    if (a.kind == Light::Kind::Spot) {
      EXPECT_FLOAT_EQ(b.inner_cone, a.inner_cone);
      EXPECT_FLOAT_EQ(b.outer_cone, a.outer_cone);
    }
    if (a.kind == Light::Kind::Area) {
      EXPECT_LT((b.right - a.right.normalized()).norm(), 1e-6f);
      EXPECT_NEAR(b.width, a.width, 1e-6f);
      EXPECT_NEAR(b.height, a.height, 1e-6f);
      EXPECT_EQ(b.samples, a.samples);
    }
  }
}

TEST(SceneGltf, InconsistentSceneIsRefusedBeforeWriting) {
  testing::TempDir dir;
  SynthScene s = MakeHall(5);
  s.scene.triangle_material.pop_back();
  EXPECT_THROW(WriteSceneGltf(s.scene, dir / "x.gltf"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "x.gltf"));
}

}  // namespace
}  // namespace vircam::synth
