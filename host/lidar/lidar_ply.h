#pragma once
// The scan files of a simulated lidar run (host/lidar/lidar_scan.h has the folder): one scan as
// binary_little_endian PLY, one vertex per return in firing order, properties in this order:
//   float x, float y, float z   metres, the sensor frame (engine/core/lidar.h)
//   float time                  seconds since the scan's start
//   float intensity             0..1
//   ushort ring                 beam index, 0 = the lowest elevation
// 22 bytes per vertex; the header may carry comment lines. No Vulkan here (the fuzz harness
// tests/fuzz/lidar_ply_fuzz.cpp builds it alone).
#include <filesystem>

#include "engine/core/lidar.h"

namespace vircam {

// Atomic (host/io/atomic_file.h). Throws std::invalid_argument if the scan's arrays differ in length.
void WriteLidarPly(const std::filesystem::path& path, const LidarScan& scan);
// Reads a PLY of exactly the layout above (and nothing after its vertices); throws
// std::runtime_error naming the file and the reason otherwise (another layout, a truncated file).
LidarScan ReadLidarPly(const std::filesystem::path& path);

}  // namespace vircam
