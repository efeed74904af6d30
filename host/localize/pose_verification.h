#pragma once
// Choosing among candidate poses of one query by how well its references, warped to each pose,
// explain the query image: dense pose verification by view synthesis (InLoc's DensePV, Taira et
// al. CVPR 2018), for scenes where repeated structure outvotes the rest (docs/localization.md,
// "Repetitive scenes").
//
// Why: in a hall whose floor and ceiling repeat exactly every p metres, a query p metres to the
// side of the references sees the floor as a reference does (the same texture from the same
// relative place), so its floor matches agree on a pose shifted by p with the right rotation and
// outnumber the matches of the walls, which agree on the true pose. Counting inliers cannot tell
// the two apart; the image can: warped to the shifted pose, the references' walls and pillars land
// where the query shows something else; warped to the true pose, everything lands where it is.
//
// How: the candidates are the poses of SolveAbsolutePoseCandidates (pose_solver.h: each the RANSAC
// winner of the correspondences the ones before it did not explain). Each reference is turned
// once into points with grey values (MakeVerificationView: its image sampled at
// `reference_width` pixels across, each sample lifted through the depth map as LiftReferencePoint
// does). For a candidate, the points of all the query's references are projected into the query
// camera and splatted into cells of `cell` query pixels (the nearest point wins), and the score is
// the normalised cross-correlation (NCC) of their grey values with the query's mean grey per
// cell, over the cells that got a point. The candidate with the highest NCC among those that cover
// at least `min_coverage` of the query's valid cells wins; ties and an empty field keep the
// RANSAC winner (the first candidate), so a query whose first pose is verified best gets exactly
// the pose plain RANSAC gives.
//
// Cells: `cell` pixels square, chosen so that a cell spans about 1.5 reference samples' angle
// (VerificationCellPixels), so that neighbouring cells rarely stay empty. A cell is valid when its
// centre pixel has a ray (a fisheye's corners do not).
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "engine/core/camera.h"
#include "engine/core/image.h"
#include "host/dataset/pose.h"
#include "host/localize/features.h"
#include "host/localize/pose_solver.h"

namespace vircam {

struct PoseVerificationOptions {
  int candidates = 1;          // poses compared per query; 1: no verification (the RANSAC winner)
  int reference_width = 512;   // references sampled at this width (at most their own)
  double min_coverage = 0.2;   // of the query's valid cells a candidate's synthesised view must cover
  // Reference samples across a depth step are dropped (LiftReferencePoint); looser than for
  // matching (features.h: 0.05), which at a few hundred pixels across drops most of a floor seen
  // at a grazing angle, and a sample blended across a small step costs a verification little.
  double max_relative_step = 0.5;
  void Check() const;          // throws std::invalid_argument
};

// A reference as world points with grey values (0..1), made once per reference.
struct VerificationView {
  std::vector<Eigen::Vector3f> points_in_world;
  std::vector<float> values;
};
VerificationView MakeVerificationView(const Image& image, const Camera& camera, const Pose& cam_from_world,
                                      const Image& depth, const PoseVerificationOptions& options);

// The query's mean grey value (0..1) per cell of `cell` x `cell` pixels, and which cells are valid.
struct VerificationQuery {
  Camera camera = Camera::Equirect(2, 1);
  int cell = 1;
  int columns = 0, rows = 0;
  std::vector<float> values;  // rows x columns
  std::vector<bool> valid;    // the cell's centre pixel has a ray
};
// Cell size in query pixels: about 1.5 reference samples (of an equirect `reference_width` wide)
// at the query's image centre, at least 1.
int VerificationCellPixels(const Camera& query_camera, int reference_width);
VerificationQuery MakeVerificationQuery(const Image& image, const Camera& camera, int cell);

struct ViewConsistency {
  double ncc = -1;        // normalised cross-correlation over the covered cells (-1 if fewer than 16)
  double coverage = 0;    // covered cells / valid cells
};
ViewConsistency ScoreViewConsistency(const VerificationQuery& query, const Pose& cam_from_world,
                                     std::span<const VerificationView* const> references);

// The index of the candidate to keep (see above); 0 when `scores` is empty.
size_t ChooseVerifiedCandidate(std::span<const ViewConsistency> scores, const PoseVerificationOptions& options);

// One query's pose from its pooled correspondences: SolveAbsolutePose's, or with
// verify.candidates > 1 the verified one of SolveAbsolutePoseCandidates (the query image and
// camera, and the views of the references that gave the correspondences). nullopt: no pose.
std::optional<PoseSolution> EstimateQueryPose(const Correspondences2D3D& correspondences, const PoseSolverOptions& solver,
                                              const PoseVerificationOptions& verify, const Image& query_image,
                                              const Camera& query_camera,
                                              std::span<const VerificationView* const> references);

}  // namespace vircam
