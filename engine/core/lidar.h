#pragma once
// A spinning multi-beam lidar (Velodyne-like): its firing pattern, its noise, and one scan's rays
// and returns along a moving pose (docs/ground_truth.md, "Lidar simulator").
//
// Sensor frame (Velodyne's): x forward, y left, z up, origin at the optical centre. vircam's camera
// frame is x right, y down, z forward; a sensor whose pose is given as a camera pose (a pose file's
// cam_from_world) is that frame rotated by lidar_from_camera_axes (LidarFromCameraAxes):
//   x_lidar = z_cam,  y_lidar = -x_cam,  z_lidar = -y_cam          (docs/conventions.md)
//
// Pattern: beam (ring) r has elevation e_r (ascending: ring 0 is the lowest); column c of a
// revolution of `columns` fires all beams at once, at time t_c = c / columns * period after the
// scan's start, at azimuth a_c = -c * 360 / columns degrees (the head spins clockwise seen from
// above, as Velodyne's do; azimuth 0 = +x, positive toward +y). The unit ray of (r, c) is
//   d = (cos e_r cos a_c, cos e_r sin a_c, sin e_r)           in the sensor frame at time t_c.
// Domain: elevations in (-90, 90) degrees, columns >= 1, rate > 0, 0 <= min_range < max_range,
// noise >= 0, dropout in [0, 1) (LidarModel::Check).
//
// Motion: a scan spans one revolution [0, period) from world_from_sensor_start to
// world_from_sensor_end (the next scan's start); column c fires from InterpolatePose(start, end,
// c / columns): rotation slerped, position interpolated linearly.
//
// Returns: the ray's closest hit in (min_range, max_range) (engine/ops/raycast.h CastRays); its
// range gets Gaussian noise of standard deviation range_noise_m, and is lost with probability
// `dropout` (both drawn from a counter-based SplitMix64 of (seed, scan index, ray index), so a
// scan's returns do not depend on which other scans are cast, or in which order). A noisy range
// outside (min_range, max_range) is dropped too. Intensity = albedo of the hit triangle's
// material x |cos| of the incidence angle (between the ray and the triangle's normal), in [0, 1].
// Points are x = range * d, in the sensor frame at the firing time t_c: the raw, motion-distorted
// cloud a driver gives (Velodyne's driver stamps the cloud with one time but measures each point
// from where the head was when it fired); p_start = sensor_start_from_world * world_from_sensor(t_c)
// * x deskews it, which LidarScanOptions::deskew does with the exact poses.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/bvh.h"
#include "engine/core/mesh.h"

namespace vircam {

struct LidarModel {
  std::string name;                   // the preset's name ("vlp16"), or what the caller calls it
  std::vector<double> elevations_deg; // per ring, ascending
  int columns = 1800;                 // firings per revolution
  double rate_hz = 10;                // revolutions (scans) per second
  double min_range_m = 0;             // returns nearer than this are lost (the sensor's blind zone)
  double max_range_m = 100;
  double range_noise_m = 0.03;        // standard deviation of the Gaussian range noise
  double dropout = 0;                 // probability that a return is lost

  int beams() const { return int(elevations_deg.size()); }
  double period_s() const { return 1.0 / rate_hz; }
  double azimuth_step_deg() const { return 360.0 / columns; }
  double column_time_s(int column) const { return double(column) / columns * period_s(); }
  // The unit ray of ring `ring`, column `column` in the sensor frame (the formula above).
  Eigen::Vector3d Direction(int ring, int column) const;
  // Throws std::invalid_argument saying which parameter is out of its domain.
  void Check() const;
};

// The presets (datasheet figures in docs/ground_truth.md):
//   vlp16  Velodyne VLP-16: 16 beams -15..+15 degrees every 2, 10 Hz, 0.2 degrees (1800 columns),
//          100 m, noise 0.03 m
//   hdl32  Velodyne HDL-32E: 32 beams -30.67..+10.67 degrees every 4/3, 10 Hz, 0.16 degrees
//          (2250 columns), 100 m, noise 0.02 m
std::vector<std::string> LidarPresetNames();
// Throws std::invalid_argument listing the names for an unknown one.
LidarModel LidarPreset(std::string_view name);

// lidar_from_camera_axes: the fixed rotation from vircam's camera axes to the sensor's (above).
Eigen::Matrix3d LidarFromCameraAxes();

// world_from_sensor at fraction s in [0, 1] of the way from a to b: slerp of the rotations, linear
// interpolation of the positions.
Eigen::Isometry3d InterpolatePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s);

// One scan's returns in firing order (column, then ring), as the PLY files store them.
struct LidarScan {
  std::vector<Eigen::Vector3f> points;  // metres, sensor frame at the firing time (or at the start: deskew)
  std::vector<float> time;              // seconds since the scan's start
  std::vector<float> intensity;         // 0..1
  std::vector<uint16_t> ring;           // 0 = the lowest beam
  size_t size() const { return points.size(); }
};

struct LidarScanOptions {
  uint64_t seed = 0;
  uint64_t scan_index = 0;  // keys the noise, with the seed
  bool deskew = false;      // points in the sensor frame at the scan's start instead of at firing
};

// The rays of one scan, index c * beams + r for ring r of column c: world-frame origin and unit
// direction from the column's interpolated pose, t in (min_range, max_range).
std::vector<CastRay> LidarScanRays(const LidarModel& model, const Eigen::Isometry3d& world_from_sensor_start,
                                   const Eigen::Isometry3d& world_from_sensor_end);

// The returns of one scan from the hits of its rays (LidarScanRays' order). `triangle_albedo`:
// per mesh triangle in [0, 1] (empty: 1 everywhere); `mesh` gives the triangles' normals.
LidarScan LidarScanFromHits(const LidarModel& model, const Eigen::Isometry3d& world_from_sensor_start,
                            std::span<const CastRay> rays,
                            std::span<const RayListHit> hits, const Mesh& mesh,
                            std::span<const float> triangle_albedo, const LidarScanOptions& options);

}  // namespace vircam
