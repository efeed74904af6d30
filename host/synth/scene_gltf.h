#pragma once
// Writing a Scene (engine/core/scene.h) as glTF 2.0 (docs/synth.md): `path` is the .gltf (JSON,
// the geometry embedded as a base64 buffer), its textures PNG files in `<stem>_textures/` beside it
// (uris relative to the .gltf), every file written atomically (host/io/atomic_file.h).
//
// What is written:
//   - one mesh, one primitive per material used (the triangles of that material, in mesh order),
//     sharing POSITION, and NORMAL / TEXCOORD_0 / COLOR_0 where the mesh has them; one node,
//     no transform (positions are already in the world);
//   - materials: pbrMetallicRoughness baseColorFactor (+ baseColorTexture), metallic 0, roughness
//     1 (the renderer is Lambertian); emissiveFactor, with KHR_materials_emissive_strength where
//     a component exceeds 1; double-sided;
//   - textures: a REPEAT sampler with trilinear filtering, each texture's image a PNG
//     (Texture::image as stored: U8, sRGB-encoded, 3 or 4 channels);
//   - lights: one node each; directional, point and spot lights as KHR_lights_punctual (the node
//     at the light's position, rotating -z onto its direction; a spot's cone angles); area lights
//     as vircam's node extras "vircam_area_light" (docs/rendering.md; the node's x along `right`,
//     -z along the normal); casts_shadows = false goes in the node's extras (glTF has no such
//     field). ReadScene reads all of it back.
// Throws std::runtime_error naming the file on a write failure, std::invalid_argument for a scene
// that is not consistent (a triangle_material per triangle, indices in range).
#include <filesystem>
#include <optional>
#include <vector>

#include "engine/core/scene.h"
#include "host/synth/scenes.h"

namespace vircam::synth {

// Where `vircam synth --scene FILE` walks (docs/synth.md): the default scene's extras
//   {"vircam_synth": {"route": [[x, z], ...], "eye_height": y,
//                     "walkable": [[x0, z0, x1, z1], ...], "blocked": [[x0, z0, x1, z1], ...],
//                     "blocked_discs": [[x, z, radius], ...]}}
// route: a closed loop on the ground plane (world x, z; at least 2 points) that references follow;
// eye_height: the cameras' world y; walkable / blocked / blocked_discs: WalkableArea (where the
// queries, off to the route's sides, may stand; empty walkable: the scene's bounds).
struct SceneWalk {
  std::vector<Vec2f> route;
  float eye_height = 1.6f;
  WalkableArea walkable;
};

// `walk`, if given, goes into the default scene's extras (what `vircam synth --gltf` writes, so
// that synthesising from the file walks the same route).
void WriteSceneGltf(const Scene& scene, const std::filesystem::path& path, const SceneWalk* walk = nullptr);

// The "vircam_synth" block of a .gltf / .glb, or nullopt if it has none. Throws
// std::runtime_error "<path>: <reason>" for a file tinygltf cannot read or a malformed block.
std::optional<SceneWalk> ReadSceneWalk(const std::filesystem::path& path);

}  // namespace vircam::synth
