#pragma once
// Lidar scans as the lidar simulator writes them, and the scan folder around them
// (docs/ground_truth.md, docs/formats.md).
//
// The scan files are host/lidar/lidar_scan.h's (vircam lidar, vircam synth --lidar): binary PLY,
// float x y z (sensor frame x forward, y left, z up), float time (s since the scan's start),
// float intensity, ushort ring. A scan folder holds scans/00000.ply ..., poses.txt (hloc form,
// sensor_from_world at each scan's start, named "scans/00000.ply"), lidar.json
// ({"scan_period_s": seconds, "points_frame": "firing_time" | "scan_start", ...}) and, for a rig,
// rig.json ({"lidar_from_camera": {qw, qx, qy, qz, tx, ty, tz}} as vircam synth --lidar writes
// it, or a 4x4 row-major, or {rotation: [qw, qx, qy, qz], translation: [x, y, z]}).
//
// Reading throws std::runtime_error "<file>: <reason>": a missing file, a header that is not this
// layout, a truncated body, a non-finite coordinate, an empty scan.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/lidar.h"
#include "host/dataset/pose.h"

namespace vircam::groundtruth {

// The scan at `path` (ReadLidarPly), refused when it has no points or a non-finite one.
LidarScan ReadScan(const std::filesystem::path& path);

struct ScanFolder {
  std::filesystem::path dir;
  PoseList poses;                  // sensor_from_world at each scan's start, in file order
  double scan_period = 0;          // s; 0 when lidar.json does not say
  // lidar.json's points_frame: "firing_time" (raw, motion-distorted: deskew), "scan_start"
  // (deskewed already), "" when it does not say.
  std::string points_frame;
  std::optional<Eigen::Isometry3d> lidar_from_camera;  // rig.json, when there is one

  std::filesystem::path ScanPath(size_t i) const { return dir / poses[i].name; }
};

// Reads DIR/poses.txt (hloc), lidar.json and rig.json if present, and checks that every scan the
// poses name exists (a folder without poses.txt, a pose with NaN, a missing scan: runtime_error
// naming the file). The scans themselves are read by ReadScanPly, one at a time.
ScanFolder OpenScanFolder(const std::filesystem::path& dir);

// Writes poses.txt (hloc) into `dir`, names as given. The register command's output.
void WriteScanPoses(const std::filesystem::path& dir, const PoseList& poses);

}  // namespace vircam::groundtruth
