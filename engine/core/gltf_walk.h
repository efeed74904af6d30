#pragma once
// Internal to engine/core (includes tinygltf): the one glTF node walk that ReadMesh
// (engine/core/mesh_io.cpp) and ReadScene (engine/core/scene_io.cpp) share. Errors throw
// std::runtime_error "<path>: <reason>", as mesh_io.h describes.
#include <cstddef>
#include <filesystem>
#include <functional>

#include <Eigen/Core>
#include <tiny_gltf.h>

#include "engine/core/mesh.h"

namespace vircam::gltf {

// Reads a .gltf / .glb (by extension); images are decoded (PNG / JPEG, tinygltf's stb_image) only
// if `decode_images`.
tinygltf::Model Load(const std::filesystem::path& path, bool decode_images);

// Calls `visit` for every node of the default scene (else scene 0, else every root node), parents
// before children, with the node's world_from_node (its transform composed down the hierarchy).
// A node's mesh index is checked before the visit.
using NodeVisitor = std::function<void(int index, const tinygltf::Node& node, const Eigen::Matrix4d& world_from_node)>;
void WalkNodes(const std::filesystem::path& path, const tinygltf::Model& model, const NodeVisitor& visit);

// One primitive's triangles in the world (POSITION, NORMAL, TEXCOORD_0, COLOR_0 as present; strips
// and fans converted; the winding flipped under a mirroring transform). Points and lines give an
// empty mesh and count in `skipped`.
Mesh PrimitiveMesh(const std::filesystem::path& path, const tinygltf::Model& model, const tinygltf::Primitive& prim,
                   const Eigen::Matrix4d& world_from_node, size_t mesh_index, size_t& skipped);

}  // namespace vircam::gltf
