#pragma once
// Absolute pose of a central camera from 2D-3D correspondences, with OpenGV's P3P (Kneip 2011):
// unit bearings in the camera frame (from any camera model, Camera::unproject, so they may cover
// the whole sphere) and points in the world frame -> cam_from_world.
//
// The estimator: RANSAC over minimal samples of 3, every P3P solution scored; each hypothesis is
// checked with Wald's sequential probability ratio test (Matas & Chum 2005) on the points in a
// fixed random order, so a wrong pose is rejected after a handful of points rather than all of
// them; each new best pose is locally optimised (non-linear refinement on its inliers, re-scored,
// repeated while the inlier set grows: LO-RANSAC, Chum et al. 2003); the number of iterations
// adapts to the best inlier ratio so far for the given confidence; the winner is refined on its
// inliers (OpenGV's optimize_nonlinear) and re-scored.
//
// The inlier test is the spherical (angular) error: the angle between the bearing f and the
// direction to the point, R p + t. Options take it in degrees; OpenGV's own threshold is
// 1 − cos(angle) (OpenGvThreshold), and its default of 1.0 accepts every point in front of the
// camera (90°). AngularThresholdDeg turns a pixel threshold into an angle for one camera.
//
// OpenGV returns world_from_camera ([R | c]); it is converted once, in pose_solver.cpp, to the
// cam_from_world Pose used everywhere else (docs/conventions.md). The translation units that include
// OpenGV are compiled without AVX (host/CMakeLists.txt; opengv_avx_guard.h stops the build otherwise): Debian's
// libopengv is built for 16-byte Eigen alignment, and AVX code expects 32 and crashes inside it.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "engine/core/camera.h"
#include "host/dataset/pose.h"

namespace vircam {

struct PoseSolverOptions {
  double threshold_deg = 1.0;   // inlier: angle(bearing, R p + t) <= this
  double confidence = 0.9999;   // of having drawn at least one all-inlier sample
  int max_iterations = 10000;   // samples drawn, at most
  int min_inliers = 6;          // fewer: no pose
  bool local_optimization = true;
  bool refine = true;           // non-linear refinement of the winner on its inliers
  uint64_t seed = 0;            // the same seed and data give the same pose
  void Check() const;           // throws std::invalid_argument saying what is wrong
};

struct PoseSolution {
  Pose cam_from_world;
  std::vector<int> inliers;   // indices into the correspondences, increasing
  int iterations = 0;         // samples drawn
  int local_optimizations = 0;
};

// bearings_in_cam[i] (unit or not: normalized here) sees points_in_world[i]. nullopt when no pose
// has min_inliers inliers (or there are fewer than 4 correspondences). Throws std::invalid_argument
// for spans of different sizes or bad options. Thread-safe (no state outside the call).
std::optional<PoseSolution> SolveAbsolutePose(std::span<const Eigen::Vector3d> bearings_in_cam,
                                              std::span<const Eigen::Vector3d> points_in_world,
                                              const PoseSolverOptions& options);

// Up to `count` poses of the same correspondences, for a caller that verifies them
// (pose_verification.h): the first is SolveAbsolutePose's (the same pose and inliers), each next
// one SolveAbsolutePose's on the correspondences that no pose before it has as an inlier (seed
// + its index), with its inliers among all of them (indices into the full spans). Stops early
// when the rest have no pose. Where repeated structure makes two places explain many matches
// each, the second place is one of these poses.
std::vector<PoseSolution> SolveAbsolutePoseCandidates(std::span<const Eigen::Vector3d> bearings_in_cam,
                                                      std::span<const Eigen::Vector3d> points_in_world,
                                                      const PoseSolverOptions& options, int count);

// The inliers of a pose at an angular threshold (the same test the solver uses).
std::vector<int> AngularInliers(const Pose& cam_from_world, std::span<const Eigen::Vector3d> bearings_in_cam,
                                std::span<const Eigen::Vector3d> points_in_world, double threshold_deg);

// OpenGV's threshold for an angle: 1 − cos(angle).
double OpenGvThreshold(double angle_deg);
// The angle, in degrees, between the rays of the image centre and a pixel `pixels` to its right
// (for an equirect: pixels · 360 / width): a pixel threshold for this camera.
double AngularThresholdDeg(const Camera& camera, double pixels);

// Eigen's static alignment in bytes in the OpenGV translation units: 16 without AVX, as in Debian's
// libopengv (tests check it; host/localize/opengv_avx_guard.h stops an AVX build of them).
int OpenGvUnitEigenAlignBytes();

// Plain OpenGV, for comparison (tools/bench/pose_bench.cpp, tests): opengv::sac::Ransac with
// AbsolutePoseSacProblem(KNEIP) at its default settings (1000 iterations at most, probability
// 0.99, samples of 4: 3 for P3P and 1 to pick among its solutions) except the threshold, which
// is OpenGvThreshold(threshold_deg) instead of the unusable default 1.0 (pass nullopt to keep
// it), its random generator at its fixed seed (randomSeed = false). Returns RANSAC's minimal-sample
// pose (OpenGV does not refine it), or with `refine` that pose after optimize_nonlinear on
// RANSAC's inliers.
struct OpenGvRansacResult {
  Pose cam_from_world;
  std::vector<int> inliers;
  int iterations = 0;
};
// OpenGV's own inlier selection for a pose (AbsolutePoseSacProblem::selectWithinDistance: inlier
// when 1 − f·(R p + t)/|R p + t| < opengv_threshold), to check the threshold's meaning against.
std::vector<int> OpenGvInliers(const Pose& cam_from_world, std::span<const Eigen::Vector3d> bearings_in_cam,
                               std::span<const Eigen::Vector3d> points_in_world, double opengv_threshold);
std::optional<OpenGvRansacResult> OpenGvRansac(std::span<const Eigen::Vector3d> bearings_in_cam,
                                               std::span<const Eigen::Vector3d> points_in_world,
                                               std::optional<double> threshold_deg, bool refine);

}  // namespace vircam
