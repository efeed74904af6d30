// glTF writing: what WriteSceneGltf writes reads back through the project's own mesh reader
// (engine/core/mesh_io.h) and through tinygltf's loader (a third party: materials, textures,
// lights) with the same geometry, materials, texture pixels and lights.
#include "host/synth/scene_gltf.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "engine/core/mesh_io.h"
#include "host/image_io.h"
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

TEST(SceneGltf, InconsistentSceneIsRefusedBeforeWriting) {
  testing::TempDir dir;
  SynthScene s = MakeHall(5);
  s.scene.triangle_material.pop_back();
  EXPECT_THROW(WriteSceneGltf(s.scene, dir / "x.gltf"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "x.gltf"));
}

}  // namespace
}  // namespace vircam::synth
