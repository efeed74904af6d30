#pragma once
// Triangle meshes: a flat, indexed mesh in the world frame, as ray casting and rendering use it.
//
// Positions are float (what the GPU traverses); triangles index them (three uint32 each, counter-
// clockwise seen from the front by glTF's convention, but ray casting is double-sided). Normals,
// UVs and vertex colours are optional (empty or one per vertex) and kept for rendering.
//
// ValidateMesh is the one check every loader runs (engine/core/mesh_io.h):
//   a NaN or infinite position, or an index past the last vertex -> std::runtime_error naming the
//   origin (usually the file), the vertex or triangle, and the reason;
//   degenerate triangles (two equal indices, or zero area: no ray can hit them) -> removed and
//   counted in MeshStats, a warning rather than an error, since fusion tools write them.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vircam {

struct Mesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<Eigen::Vector3f> normals;  // empty, or one per position
  std::vector<Eigen::Vector2f> uvs;      // empty, or one per position
  std::vector<Eigen::Vector4f> colors;   // empty, or one per position (linear RGBA in 0..1)

  size_t vertex_count() const { return positions.size(); }
  size_t triangle_count() const { return triangles.size(); }
  // Appends `other` (its indices shifted). An attribute present in only one of the two is dropped.
  void Append(const Mesh& other);
};

struct MeshStats {
  size_t vertices = 0;
  size_t triangles = 0;              // after removing the degenerate ones
  size_t degenerate_removed = 0;     // repeated index or zero area
  Eigen::Vector3f bounds_min = Eigen::Vector3f::Zero();
  Eigen::Vector3f bounds_max = Eigen::Vector3f::Zero();
};

// Checks `mesh` in place (see the top of this file). `origin` starts every error message. If
// `kept_triangles` is given, it receives the original index of every triangle kept, in order, so
// per-triangle data (a Scene's materials) can follow the removal.
MeshStats ValidateMesh(Mesh& mesh, std::string_view origin, std::vector<uint32_t>* kept_triangles = nullptr);

// Procedural meshes, for tests, benchmarks and the analytic checks of ray casting.
// A UV sphere of `radius` centred at `center`: `rings` >= 2 latitude bands, `segments` >= 3 around.
// Every vertex lies on the sphere; the surface is closed (shared vertices, no gaps).
Mesh MakeUvSphere(const Eigen::Vector3f& center, float radius, int rings, int segments);
// The six faces of the axis-aligned box [lo, hi], each split into n x n quads (2 triangles each).
// Closed, with shared vertices along the edges.
Mesh MakeBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int n = 1);
// The largest distance between the sphere of MakeUvSphere(rings, segments) and its tessellation,
// as a fraction of the radius: the tessellation's chords and flat quads lie inside the sphere by at
// most this much. (Bound: 1 - cos of half the angular diagonal of the largest cell.)
double UvSphereMaxRelativeError(int rings, int segments);

}  // namespace vircam
