#pragma once
// Localizing a 360Loc scene's queries against its 360° references (issue 7): `vircam localize`.
//
// For every query sequence (query_360/ and query_<camera>/, restricted to `cameras` if given) and
// every image in its image/ folder: SIFT/RootSIFT features (features.h); its top-k references from
// the retrieval pairs (hloc pairs files, pairs.h: names relative to the scene root, or to the
// query or mapping folder as when hloc ran on that folder; every name must resolve, else a
// std::runtime_error names the first bad line and the rule; the rule used is reported); for each
// reference, mutual ratio-test matches, each reference keypoint lifted to a world point through
// the reference's depth map (default `mapping/<seq>/depth/<frame>.exr`, float range in metres, 0 =
// no hit; <frame> = the image's name without its extension; depth_dir, depth_format, depth_scale)
// and pose (camera_pose.json); the query keypoints' bearings through the query's camera
// (camera_config/<camera>.yaml, whose absence fails the sequence's queries with the file named; a
// 360 query is the equirect of its image size); correspondences pooled over the top-k; the pose by
// SolveAbsolutePose with the threshold in pixels converted to an angle for the query's camera (with
// verify.candidates > 1, EstimateQueryPose's verified candidate: pose_verification.h).
// With `hloc_features` and `hloc_matches` (hloc_import.h), keypoints and matches come from hloc's
// HDF5 files instead of SIFT: images looked up by the names the pairs files give them, pairs by
// hloc's pair keys; a query or reference missing from the features file, or a pair missing from
// the matches file, fails that query with the name in its log line.
//
// Writes, atomically, for each query sequence <group>/<seq>:
//   out/<group>/<seq>.txt   hloc results (name qw qx qy qz tx ty tz, cam_from_world) of the
//                           queries that got a pose; names as in the sequence's camera_pose.json
//                           (the image file names), ready for `vircam eval`
//   out/360loc/<group>/<seq>.txt  the same poses in 360Loc's form (its pose/*.txt: name x y z qw qx
//                           qy qz, camera centre and camera-to-world rotation); `vircam eval
//                           --results out/360loc --format 360loc-txt` reads it
//   out/<group>/<seq>.log   one line per query: name, references used, matches,
//                           correspondences, inliers, milliseconds, and `ok` or why it failed
//   hloc_results (if set)   all of the above .txt in one file, names with their folders
// A query whose image cannot be read or whose references cannot be (a missing depth map, pose,
// ...) is logged with the reason and counted failed; the others still run.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "host/dataset/loc360.h"
#include "host/jobs/job.h"
#include "host/localize/features.h"
#include "host/localize/pose_solver.h"
#include "host/localize/pose_verification.h"

namespace vircam {

struct LocalizeOptions {
  std::vector<std::string> cameras;                // query cameras; empty: all
  std::vector<std::filesystem::path> pairs;        // retrieval pairs files (at least one)
  int top_k = 5;
  FeatureOptions reference_features;               // max_width 1228 (360Loc's reference width)
  FeatureOptions query_features = {.max_width = 0, .max_features = 8000, .root_sift = true};
  double ratio = 0.8;
  double threshold_px = 3.0;                       // converted per query camera (AngularThresholdDeg)
  PoseSolverOptions solver;                        // threshold_deg is set from threshold_px
  PoseVerificationOptions verify;                  // candidates > 1: verified poses (pose_verification.h)
  DepthLiftOptions depth;
  // The references' depth maps: <depth_dir>/<stem>.<ext of depth_format>, `{seq}` in depth_dir
  // replaced by the mapping sequence's name (default: <scene>/mapping/<seq>/depth); exr (float,
  // one channel), png (16-bit, one channel) or npy (host/io/npy.h); values times depth_scale are
  // metres (0: 1 for exr and npy, 0.001 for png, millimetres as `vircam depth --png-mm` writes).
  std::string depth_dir;
  std::string depth_format = "exr";
  double depth_scale = 0;
  std::filesystem::path hloc_features, hloc_matches;  // both or neither (empty: built-in SIFT)
  // Also one hloc results file for the whole run (as hloc's localize_sfm writes), names
  // `<group>/<seq>/image/<file>`: every chosen sequence's results, this run's and earlier ones'.
  std::filesystem::path hloc_results;
  std::function<void(const std::string&)> on_sequence;  // called with "<group>/<seq>: ..." lines
  // The job (host/jobs/job.h) whose items are the query sequences chosen, in the order above, with
  // their three outputs: its shard, resume (a sequence whose outputs exist is skipped unless
  // force) and counts (a sequence is written, or failed when a query of it could not be
  // processed; its files are written either way). nullptr: every sequence, rewritten.
  Job* job = nullptr;
  void Check() const;                              // throws std::invalid_argument
};

struct LocalizeSummary {
  size_t sequences = 0;
  size_t queries = 0;
  size_t localized = 0;
  size_t failed = 0;  // could not be processed (unreadable input); not counted in localized
  size_t skipped = 0;  // sequences skipped by the job (outputs there, or another shard's)
  bool ok() const { return failed == 0; }
};

LocalizeSummary LocalizeScene(const Loc360Scene& scene, const std::filesystem::path& out_dir,
                              const LocalizeOptions& options);

}  // namespace vircam
