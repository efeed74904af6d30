#pragma once
// Mesh files -> vircam::Mesh (engine/core/mesh.h), in the world frame.
//
//   .gltf .glb  glTF 2.0 through tinygltf: the default scene (else scene 0, else every root node),
//               node transforms (matrix or TRS) applied down the hierarchy; TRIANGLES primitives
//               (strips and fans are converted); POSITION, NORMAL, TEXCOORD_0, COLOR_0;
//               points and lines are skipped (counted). Textures are not decoded here.
//   .ply .obj   through assimp (Debian 12 has no PLY library of its own; assimp reads ASCII and
//   .stl .off   binary PLY as TSDF / VDB fusion tools write them, OBJ with its groups, and more);
//   (others     polygons are triangulated, node transforms applied.
//   assimp reads)
//
// Every mesh passes ValidateMesh: NaN / inf positions and out-of-range indices are errors,
// degenerate triangles are removed and counted. Errors throw std::runtime_error "<path>: <reason>":
// a missing or unreadable file, a parse error, an unknown extension, a file without triangles.
#include <filesystem>

#include "engine/core/mesh.h"

namespace vircam {

struct MeshFileStats : MeshStats {
  size_t skipped_primitives = 0;  // points / lines primitives (glTF) that are not triangles
};

Mesh ReadMesh(const std::filesystem::path& path, MeshFileStats* stats = nullptr);

// Whether ReadMesh picks a reader for this file name (by extension, any case).
bool IsMeshFile(const std::filesystem::path& path);

}  // namespace vircam
