#pragma once
// Simulated lidar runs (docs/ground_truth.md, "Lidar simulator"): the scans of a spinning lidar
// (engine/core/lidar.h) along a trajectory through a scene, cast on the GPU (engine/ops/raycast.h
// CastRays) or on the CPU (CastRaysCpu), and their files.
//
// A run's folder (what `vircam lidar --out DIR` and `vircam synth --lidar` write as DIR/lidar/):
//   scans/00000.ply ...  one scan (revolution) each: binary_little_endian PLY, one vertex per
//                        return in firing order (column, then ring), properties in this order:
//                        float x, float y, float z   metres, the sensor frame (x forward, y left,
//                                                    z up) at the point's firing time (the raw,
//                                                    motion-distorted cloud), or at the scan's
//                                                    start with deskew
//                        float time                  seconds since the scan's start
//                        float intensity             0..1
//                        ushort ring                 beam index, 0 = the lowest elevation
//   poses.txt            hloc format (name qw qx qy qz tx ty tz): sensor_from_world at each
//                        scan's start, name = "scans/00000.ply"
//   lidar.json           the model (preset name, beams' elevations, columns, rate, ranges, noise,
//                        dropout), the scan period, the seed, deskew, the scan count
// Scan k starts at trajectory pose k and moves to pose k + 1 during its period (the last one, with
// no pose after it, stands still). Files are written atomically; the run is a job of one item per
// scan (host/jobs/job.h): a scan whose PLY exists is skipped unless forced, shards split the scans,
// every shard writes poses.txt and lidar.json whole. A scan with no return fails alone ("no
// returns: no geometry within ... of the sensor").
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "engine/core/bvh.h"
#include "engine/core/lidar.h"
#include "engine/core/scene.h"
#include "host/jobs/job.h"
#include "host/lidar/lidar_ply.h"

namespace vircam {

namespace gpu {
class Context;
}

// Per mesh triangle, the albedo a lidar sees: the luminance (Rec. 709) of its material's base
// colour times the mean of its base-colour texture (linear); 1 for a material without colour.
std::vector<float> TriangleAlbedo(const Scene& scene);

// Casts the scans of one scene; on `context`'s GPU, or on the CPU where it is nullptr.
class LidarScanner {
 public:
  // `triangle_albedo`: per mesh triangle (empty: 1). `mesh` must outlive the scanner. Throws
  // std::invalid_argument for a mesh without triangles.
  LidarScanner(const Mesh& mesh, std::vector<float> triangle_albedo, gpu::Context* context);
  ~LidarScanner();
  // The scans from each world_from_sensor_start[i] to world_from_sensor_end[i], in one GPU
  // submission; scan i is keyed by options.scan_index + i.
  std::vector<LidarScan> Scan(const LidarModel& model, std::span<const Eigen::Isometry3d> world_from_sensor_start,
                              std::span<const Eigen::Isometry3d> world_from_sensor_end,
                              const LidarScanOptions& options) const;
  const Bvh& bvh() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct LidarRunOptions {
  LidarModel model;
  uint64_t seed = 0;
  bool deskew = false;
  int batch = 8;  // scans per GPU submission
};

// Writes the run's folder `dir` (the layout above) for scans starting at world_from_sensor[k],
// as `job`'s items. Throws std::invalid_argument for an empty trajectory, a non-finite pose or bad
// options (before anything is written).
void WriteLidarRun(const LidarScanner& scanner, std::span<const Eigen::Isometry3d> world_from_sensor,
                   const LidarRunOptions& options, const std::filesystem::path& dir, Job& job);

}  // namespace vircam
