#pragma once
// Trajectory error of an estimated trajectory against the exact one (Sturm et al. 2012, the TUM
// RGB-D benchmark's definitions, as evo computes them).
//
//   ATE  absolute trajectory error: the distances |c_est,i - c_ref,i| between the sensor centres
//        (world_from_sensor translations), after aligning the estimate to the reference by the
//        rigid transform S that minimises them (Umeyama 1991 / Horn 1987, no scale), or with S = I
//        when the two share a frame (`align = false`: the map is anchored at the first exact pose).
//   RPE  relative pose error over `delta` steps: E_i = (Q_i^-1 Q_{i+d})^-1 (P_i^-1 P_{i+d}) with
//        Q the reference and P the estimate, both world_from_sensor; its translation norm (m) and
//        rotation angle (degrees). Independent of any alignment.
// Statistics are RMSE, mean, median and max over the poses (ATE) or pairs (RPE).
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "host/dataset/pose.h"

namespace vircam::groundtruth {

struct ErrorStats {
  double rmse = 0, mean = 0, median = 0, max = 0;
  size_t count = 0;
};
ErrorStats Stats(std::vector<double> values);

struct TrajectoryError {
  ErrorStats ate;            // m
  ErrorStats rpe_translation;  // m per `delta` steps
  ErrorStats rpe_rotation;     // degrees per `delta` steps
  Eigen::Isometry3d ref_from_est = Eigen::Isometry3d::Identity();  // the alignment S used
  bool aligned = false;
};

// The rigid transform ref_from_est minimising sum |ref_i - S est_i|^2 (Umeyama, no scale).
// Needs at least 3 points that are not all on one line for a unique rotation (fewer: the best
// translation, identity rotation).
Eigen::Isometry3d AlignRigid(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& ref);

// Pairs the two lists by name (every estimate must have a reference: std::invalid_argument naming
// the first that has none), in the estimate's order. Poses are sensor_from_world (pose.h).
TrajectoryError CompareTrajectories(const PoseList& estimate, const PoseList& reference, bool align, int delta = 1);

}  // namespace vircam::groundtruth
