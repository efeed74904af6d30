#pragma once
// Synthetic 2D-3D correspondences with exact ground truth, for the pose solver's tests and
// benchmark: pixels drawn uniformly over a camera's valid image, depths uniform in
// [min_depth, max_depth] along each pixel's ray, pixel noise added before the bearing is taken
// through the camera model (so a 360° camera's bearings cover the whole sphere), and a fraction of
// the correspondences made outliers by pairing the bearing with another pixel's world point.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "engine/core/camera.h"
#include "host/dataset/pose.h"

namespace vircam {

struct SyntheticCorrespondenceOptions {
  int count = 500;
  double outlier_fraction = 0;  // [0, 1]
  double pixel_noise = 0;       // standard deviation, pixels, on each axis
  double min_depth = 2, max_depth = 20;
  uint64_t seed = 0;
};

struct SyntheticCorrespondences {
  std::vector<Eigen::Vector3d> bearings_in_cam;  // unit
  std::vector<Eigen::Vector3d> points_in_world;
  std::vector<bool> inlier;                      // ground truth
};

SyntheticCorrespondences MakeSyntheticCorrespondences(const Camera& camera, const Pose& cam_from_world,
                                                      const SyntheticCorrespondenceOptions& options);

}  // namespace vircam
