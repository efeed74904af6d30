#pragma once
// A renderable scene: one flat triangle mesh (engine/core/mesh.h) plus what shading needs — a
// material per triangle, the materials' textures, and lights. It is what `vircam render` reads from
// glTF and what the procedural scenes of `vircam synth` build and write as glTF + PNG.
//
// Conventions:
//   - world frame and units as the rest of vircam (metres; docs/conventions.md), positions already in the
//     world (glTF node transforms applied, as ReadMesh does);
//   - colours are linear RGB in 0..1 (glTF's baseColorFactor and vertex COLOR_0 are linear;
//     base-colour textures are sRGB-encoded 8-bit images, decoded to linear when sampled);
//   - a triangle's colour = material.base_color · texture(uv) (if the material has one) ·
//     vertex colour (if the mesh has them), glTF's metallic-roughness base colour without the
//     metallic/roughness terms (the renderer is diffuse: Lambert);
//   - lights follow KHR_lights_punctual: a directional light shines along `direction` (world, unit),
//     a point light sits at `position`, a spot light sits at `position` and points along
//     `direction` with the extension's cone (full intensity inside inner_cone, its smooth falloff
//     to 0 at outer_cone); intensity in the extension's units (lux for directional, candela for
//     point and spot, falling off as 1/d² and smoothly to 0 at `range` if range > 0);
//   - an area light (vircam's own; glTF has none, docs/rendering.md says how a file gives one) is a
//     rectangle width × height centred at `position`, spanning `right` (width) and
//     up = right × direction (height), emitting radiance colour · intensity, Lambertian, to the
//     side `direction` points to; sampled by samples × samples shadow rays (a fixed stratified
//     pattern, so renders are deterministic).
#include <cstdint>
#include <string>
#include <string_view>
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
  enum class Kind { Directional, Point, Spot, Area };
  Kind kind = Kind::Directional;
  Eigen::Vector3f color = Eigen::Vector3f::Ones();       // linear RGB
  float intensity = 1.f;                                 // lux (directional), candela (point, spot),
                                                         // radiance (area)
  Eigen::Vector3f direction = Eigen::Vector3f(0, 0, 1);  // directional: where the light travels;
                                                         // spot: the cone's axis; area: its normal,
                                                         // the side it emits to
  Eigen::Vector3f position = Eigen::Vector3f::Zero();    // point, spot, area (the rectangle's centre)
  float range = 0.f;                                     // point, spot: 0 = unlimited
  // Spot: angles from the axis in radians, 0 <= inner < outer <= pi/2 (KHR_lights_punctual's
  // defaults). Between them the intensity falls as the extension's reference code:
  // clamp((cos a - cos outer) / (cos inner - cos outer), 0, 1)^2.
  float inner_cone = 0.f;
  float outer_cone = 0.7853981633974483f;
  // Area: the rectangle spans position ± right · width/2 ± up · height/2, up = right × direction
  // (a node's +x, +y with direction its -z). `right` is made orthogonal to direction when used.
  Eigen::Vector3f right = Eigen::Vector3f(1, 0, 0);
  float width = 1.f, height = 1.f;  // metres
  int samples = 4;                  // shadow rays per side: samples² per shading point (1..16)
  bool casts_shadows = true;
};

// "directional", "point", "spot", "area": the kinds' names (Python's lights= dicts and Scene.lights).
std::string_view LightKindName(Light::Kind kind);
std::vector<std::string_view> LightKindNames();  // in enum order
// Throws std::invalid_argument "light kind 'NAME': use directional, point, spot or area" for any other name.
Light::Kind LightKindFromName(std::string_view name);

struct Scene {
  Mesh mesh;                                 // uvs / colors / normals optional, one per vertex
  std::vector<uint32_t> triangle_material;   // one per mesh triangle, index into materials
  std::vector<Material> materials;           // at least one
  std::vector<Texture> textures;
  std::vector<Light> lights;                 // the scene file's lights (render options may add/replace)
};

}  // namespace vircam
