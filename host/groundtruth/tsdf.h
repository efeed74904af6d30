#pragma once
// TSDF fusion of registered lidar scans into a triangle mesh (Open3D's ScalableTSDFVolume,
// Curless & Levoy 1996, marching cubes on extraction). Open3D stays inside tsdf.cpp.
//
// Open3D's TSDF integrates depth images seen through pinhole intrinsics, so each scan is first
// drawn into the six faces of a cube around its sensor (90° pinholes, `face_size` pixels square,
// z-depth). A lidar's points are sparse (VLP-16: 2° between beams), and a depth image's pixel is
// what the TSDF takes as the surface along every ray through it, so a point is not just dropped
// into its pixel (that alone left depth errors of the pixel's footprint times the slope: 4-7 cm on
// a box room) but splatted: every pixel within `splat_deg` of it gets the depth where the pixel
// centre's ray meets the point's tangent plane (normal from its neighbours within
// `normal_radius`), the nearest splat winning. `splat_deg` should be about half the lidar's
// largest angular gap (VLP-16: 1.2°), so the splats of neighbouring beams meet.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/core/mesh.h"
#include "host/dataset/pose.h"

namespace vircam::groundtruth {

struct TsdfOptions {
  double voxel = 0.05;      // m, the TSDF's voxel edge
  double truncation = 0;    // m, the SDF truncation; 0: 4 voxels
  int face_size = 256;      // px, each cube face's width and height
  double splat_deg = 1.2;   // a point's splat radius (angle at the sensor)
  double normal_radius = 0.5;  // m, the neighbourhood of a point's normal
  double max_depth = 40;    // m, points farther from the sensor are not integrated
  std::string Check() const;
  double Truncation() const { return truncation > 0 ? truncation : 4 * voxel; }
};

struct FuseStats {
  size_t scans = 0, points = 0, faces_integrated = 0;
};

// `points[i]` (sensor frame, deskewed) seen from `poses[i]` (sensor_from_world). The mesh is in
// the world frame. Throws std::invalid_argument for sizes that differ or bad options, and
// std::runtime_error if nothing was fused (no surface).
Mesh FuseScans(const std::vector<std::vector<Eigen::Vector3d>>& points, const PoseList& poses,
               const TsdfOptions& options, FuseStats* stats = nullptr);

// A mesh as binary little-endian PLY (float x y z; uchar-counted int face lists), atomically.
// engine/core/mesh_io.h reads it back (through assimp).
void WriteMeshPly(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace vircam::groundtruth
