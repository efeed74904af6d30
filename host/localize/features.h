#pragma once
// Local features, matching and 2D-3D correspondences for localization (issue 7).
//
//   features     OpenCV SIFT on the 8-bit grey image, optionally resized so its width is at most
//                `max_width` (360Loc's references: 1228 wide), RootSIFT (Arandjelović & Zisserman
//                2012: L1-normalise, square root) by default. Keypoints are returned in vircam's
//                pixel convention (docs/conventions.md: (0,0) is the top-left corner, pixel centres
//                at +0.5) at the full image's scale: OpenCV puts pixel centres at integers, so
//                x_vircam = (x_cv + 0.5) · (full width / resized width).
//   matching     mutual nearest neighbours in L2 whose best distance is below `ratio` × the second
//                best (Lowe's ratio test), in both directions.
//   2D-3D        a reference keypoint → its ray through the reference camera × the range at that
//                pixel in the reference's depth map (float metres along the unit ray, 0 = no hit;
//                the depth map may be smaller or larger than the image: the keypoint is scaled to
//                it) → a world point through the reference's pose. A keypoint whose 3×3 depth
//                neighbourhood spans a relative range above `max_relative_step` straddles a depth
//                discontinuity and is rejected rather than blended across. A query keypoint → its
//                unit bearing through the query camera (Camera::unproject).
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/core/camera.h"
#include "engine/core/image.h"
#include "host/dataset/pose.h"

namespace vircam {

struct FeatureOptions {
  int max_width = 1228;       // resize wider images to this width before detection (0: never)
  int max_features = 8000;    // strongest kept (0: all)
  bool root_sift = true;
  void Check() const;         // throws std::invalid_argument
};

struct Features {
  std::vector<Eigen::Vector2d> keypoints;  // vircam pixel coordinates in the full-size image
  std::vector<float> descriptors;          // keypoints.size() rows of `dim` floats
  int dim = 128;
  size_t size() const { return keypoints.size(); }
  const float* descriptor(size_t i) const { return descriptors.data() + i * size_t(dim); }
};

// The image as 8-bit grey, one channel (RGB by Rec.709 luma; alpha dropped): what SIFT sees.
Image GreyImage(const Image& image);
// Any pixel type and channel count (converted to 8-bit grey: GreyImage).
Features ExtractFeatures(const Image& image, const FeatureOptions& options = {});
// Only keypoints where `mask` (U8, one channel, the image's size) is nonzero: the part of a VC1
// sphere or a virtual view that the camera sees.
Features ExtractFeatures(const Image& image, const FeatureOptions& options, const Image& mask);

struct Match {
  int query = 0;      // index into the query's features
  int reference = 0;  // index into the reference's features
};
// Mutual nearest neighbours passing the ratio test both ways, ordered by query index.
std::vector<Match> MatchFeatures(const Features& query, const Features& reference, double ratio = 0.8);

struct DepthLiftOptions {
  double max_relative_step = 0.05;  // (max − min) / min over the 3×3 neighbourhood
  void Check() const;
};
// The world point seen at reference pixel `px` (full-image coordinates of a `camera`-sized image),
// or nullopt: no ray, no depth (0, non-finite), or a depth discontinuity.
std::optional<Eigen::Vector3d> LiftReferencePoint(const Camera& camera, const Pose& cam_from_world,
                                                  const Image& depth, const Eigen::Vector2d& px,
                                                  const DepthLiftOptions& options = {});

// Pooled 2D-3D correspondences for one query.
struct Correspondences2D3D {
  std::vector<Eigen::Vector3d> bearings_in_cam;  // query bearings, unit
  std::vector<Eigen::Vector3d> points_in_world;
  std::vector<Eigen::Vector2d> query_pixels;
};
// Appends the matches of one reference (its camera, pose, features and depth map) to `out`;
// returns how many were added (matches whose query pixel has no ray or whose reference point
// cannot be lifted are dropped).
size_t AddCorrespondences(const Camera& query_camera, const Features& query, const Camera& reference_camera,
                          const Pose& reference_cam_from_world, const Features& reference, const Image& reference_depth,
                          const std::vector<Match>& matches, Correspondences2D3D& out,
                          const DepthLiftOptions& options = {});

}  // namespace vircam
