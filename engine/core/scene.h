#pragma once
// A renderable scene: one flat triangle mesh (engine/core/mesh.h) plus what shading needs — a
// material per triangle, the materials' textures, and lights. It is what `vircam render` reads from
// glTF and what the procedural scenes of `vircam synth` build and write as glTF + PNG.
//
// Conventions:
//   - world frame and units as the rest of vircam (metres; DESIGN.md), positions already in the
//     world (glTF node transforms applied, as ReadMesh does);
//   - colours are linear RGB in 0..1 (glTF's baseColorFactor and vertex COLOR_0 are linear;
//     base-colour textures are sRGB-encoded 8-bit images, decoded to linear when sampled);
//   - a triangle's colour = material.base_color · texture(uv) (if the material has one) ·
//     vertex colour (if the mesh has them), glTF's metallic-roughness base colour without the
//     metallic/roughness terms (the renderer is diffuse: Lambert);
//   - lights follow KHR_lights_punctual: a directional light shines along `direction` (world, unit),
//     a point light sits at `position`; intensity in the extension's units (lux for directional,
//     candela for point, falling off as 1/d² and smoothly to 0 at `range` if range > 0).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/core/image.h"
#include "engine/core/mesh.h"

namespace vircam {

struct Texture {
  std::string name;  // for messages: the glTF image's uri or name
  Image image;       // U8, 3 or 4 channels, sRGB-encoded; wraps (glTF's default REPEAT)
};

struct Material {
  std::string name;
  Eigen::Vector4f base_color = Eigen::Vector4f::Ones();  // linear RGBA factor
  int base_color_texture = -1;                           // index into Scene::textures, or -1
  Eigen::Vector3f emissive = Eigen::Vector3f::Zero();    // linear RGB added unlit (lamps, screens)
};

struct Light {
  enum class Kind { Directional, Point };
  Kind kind = Kind::Directional;
  Eigen::Vector3f color = Eigen::Vector3f::Ones();           // linear RGB
  float intensity = 1.f;                                     // lux (directional) or candela (point)
  Eigen::Vector3f direction = Eigen::Vector3f(0, 0, 1);      // directional: where the light travels
  Eigen::Vector3f position = Eigen::Vector3f::Zero();        // point
  float range = 0.f;                                         // point: 0 = unlimited
  bool casts_shadows = true;
};

struct Scene {
  Mesh mesh;                                 // uvs / colors / normals optional, one per vertex
  std::vector<uint32_t> triangle_material;   // one per mesh triangle, index into materials
  std::vector<Material> materials;           // at least one
  std::vector<Texture> textures;
  std::vector<Light> lights;                 // the scene file's lights (render options may add/replace)
};

}  // namespace vircam
