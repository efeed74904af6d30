#pragma once
// Scan registration: point-to-plane ICP (Open3D's RegistrationICP, Chen & Medioni 1992), scan to
// map, building the mapping trajectory from an odometry guess; and query scans aligned to a map.
// Open3D stays inside registration.cpp: nothing here needs its headers (docs/ground_truth.md).
//
// Frames: poses are sensor_from_world (host/dataset/pose.h); points of a scan are in its sensor
// frame. Every option is in metres (or as named).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "host/dataset/pose.h"
#include "host/groundtruth/scan.h"

namespace vircam::groundtruth {

struct IcpOptions {
  // Coarse to fine: one ICP run per distance, each starting where the previous one ended.
  std::vector<double> max_correspondence = {1.0, 0.3, 0.1};
  int max_iterations = 40;      // per stage
  double normal_radius = 1.0;   // target normals from the neighbours within this radius ...
  int normal_neighbours = 30;   // ... at most this many (only where they span a surface)
  double source_voxel = 0.1;    // the source is thinned to one point per voxel first (0: not)
  std::string Check() const;    // "" when valid, else what is wrong
};

struct IcpResult {
  Eigen::Isometry3d target_from_source = Eigen::Isometry3d::Identity();
  double fitness = 0;      // share of source points with a correspondence in the last stage
  double inlier_rmse = 0;  // m, over those correspondences
};

// Aligns `source` (its own frame) to `target` (target frame) starting from `initial`
// (target_from_source). Throws std::invalid_argument for empty clouds or bad options.
IcpResult AlignPointToPlane(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                            const Eigen::Isometry3d& initial, const IcpOptions& options = {});

// Removes the motion distortion of a scan taken while the sensor moved by `start_from_end`
// (the sensor frame at the scan's start from the frame a scan period later) over `period`
// seconds, at constant velocity: the point of time t moves by the interpolated motion
// (rotation slerped, translation linear in t / period) into the scan-start frame.
std::vector<Eigen::Vector3d> Deskew(const LidarScan& scan, const Eigen::Isometry3d& start_from_end, double period);
std::vector<Eigen::Vector3d> ToDouble(const LidarScan& scan);  // the points as they are
// The motion of scan i along a trajectory (sensor_from_world poses): poses[i]^-1 poses[i+1] as
// start_from_end; the last scan takes the step before it (constant velocity).
Eigen::Isometry3d StepToNext(const PoseList& poses, size_t i);

struct MappingOptions {
  IcpOptions icp;
  double map_voxel = 0.1;        // the map keeps one point per voxel
  double local_map_radius = 15;  // each scan is registered to the map within this box half-size
  bool deskew = true;            // needs a scan period (ScanFolder::scan_period > 0)
  std::string Check() const;
};

struct MappingResult {
  PoseList poses;                // estimated sensor_from_world, the scans' names
  std::vector<IcpResult> icp;    // per scan (the first, the anchor, is empty)
  std::vector<Eigen::Vector3d> map;  // the map's points, world frame (thinned)
};

// Scan-to-map mapping: scan 0 anchors the map at guess[0]; scan i starts from the previous
// estimate moved by the guess's own motion (guess[i-1]^-1 guess[i], what odometry gives), is
// registered to the map and added to it. `scans[i]` goes with `guess[i]`. With deskew, each scan
// is deskewed with the guess's motion to the next scan over `period` s (the last with the one
// before). Throws std::invalid_argument for sizes that differ or bad options.
MappingResult MapScans(const std::vector<LidarScan>& scans, const PoseList& guess, double period,
                       const MappingOptions& options);

// Each query scan registered to a fixed map (world frame) from its guess; deskewed as above
// (consecutive query poses are one sequence).
MappingResult LocalizeScans(const std::vector<LidarScan>& scans, const PoseList& guess, double period,
                            const std::vector<Eigen::Vector3d>& map, const MappingOptions& options);

// What odometry would give: the exact trajectory's steps, each perturbed by a seeded random walk
// (per step a translation of sigma_translation m and a rotation of sigma_rotation_deg degrees
// per axis, normal), chained from the exact first pose. Deterministic in the seed.
PoseList DriftingGuess(const PoseList& exact, double sigma_translation, double sigma_rotation_deg, uint64_t seed);
// Each pose perturbed on its own (not chained): a guess for aligning queries.
PoseList PerturbedGuess(const PoseList& exact, double sigma_translation, double sigma_rotation_deg, uint64_t seed);

}  // namespace vircam::groundtruth
