#pragma once
// Scene files -> vircam::Scene (engine/core/scene.h), in the world frame.
//
//   .gltf .glb  glTF 2.0 through tinygltf, the same node walk as ReadMesh (engine/core/mesh_io.h):
//               every TRIANGLES primitive with its material: pbrMetallicRoughness.baseColorFactor,
//               baseColorTexture (sampled with TEXCOORD_0; the sampler's wrap modes are not read:
//               textures repeat), emissiveFactor (times KHR_materials_emissive_strength);
//               vertex COLOR_0; textures decoded (PNG / JPEG, tinygltf's stb_image) to 8-bit RGB(A);
//               KHR_lights_punctual directional, point and spot lights with their node's transform
//               (point and spot lights at the node's origin, directional ones shining and spot
//               cones pointing along its -Z; the spot's inner / outer cone angles); vircam area
//               lights from a node's extras {"vircam_area_light": {...}} (docs/rendering.md); a light
//               node's extras {"casts_shadows": false} (as host/synth writes it) turns its shadows off.
//               A primitive without a material gets a default white one.
//   others      (.ply .obj ... as ReadMesh reads them): one default white material, the file's
//               vertex colours if it has any, no textures, no lights.
//
// The mesh passes ValidateMesh (degenerate triangles removed with their materials). Errors throw
// std::runtime_error "<path>: <reason>": everything ReadMesh reports, a texture file that is
// missing or does not decode, a material / texture / image / light index out of range.
#include <cstddef>
#include <filesystem>

#include "engine/core/mesh_io.h"
#include "engine/core/scene.h"

namespace vircam {

struct SceneFileStats : MeshFileStats {};

Scene ReadScene(const std::filesystem::path& path, SceneFileStats* stats = nullptr);

}  // namespace vircam
