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
//                           correspondences, inliers, milliseconds (the query's, then its
//                           features', references' loading, matching's and pose's), and `ok` or
//                           why it failed
//   out/<group>/<seq>.shard-<I>-of-<N>.journal  while a sequence is not complete: a line per
//                           query done by shard I/N (its pose in hexadecimal floats, its log
//                           line), appended as each ends, so that a killed run resumes and the
//                           shards' queries add up; the run that completes a sequence writes its
//                           three files from the records, in image order, and removes its journals
//   hloc_results (if set)   all of the above .txt in one file, names with their folders
// A query whose image cannot be read or whose references cannot be (a missing depth map, pose,
// ...) is logged with the reason and counted failed; the others still run.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "host/dataset/loc360.h"
#include "host/jobs/job.h"
#include "host/localize/features.h"
#include "host/localize/reference_cache.h"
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
  // The job (host/jobs/job.h) whose items are the queries of the sequences chosen, in the order
  // above (images in order): its shard (query index modulo N), resume (a query in a journal, or
  // of a sequence whose outputs exist, is skipped unless force) and counts (a query is written,
  // or failed when it could not be processed; it is in its sequence's files either way).
  // nullptr: every query, rewritten.
  Job* job = nullptr;
  // At scale (docs/localization.md): queries localized on this many threads (0: one per hardware
  // thread; the outputs are the same bytes for any count); the references' features and depth
  // kept in an LRU cache of at most this many bytes (0: DefaultMemoryBudget, host/stream); with
  // merge_only no query is localized: the sequences whose queries are all in the shards' journals
  // are written, each one that is not is a failure of the job naming how many queries it lacks.
  int threads = 0;
  size_t reference_cache_bytes = 0;
  bool merge_only = false;
  void Check() const;                              // throws std::invalid_argument
};

// Per query camera, over the queries of the run's shard whose log lines are known (localized by
// this run, by an earlier one or by another shard): the outcomes, and the milliseconds of each
// step summed (ms = the whole query: image reading, features, references, matching, pose).
struct CameraSummary {
  size_t queries = 0, localized = 0, no_pose = 0, no_pairs = 0, failed = 0;
  size_t timed = 0;  // queries with the five times below (logs of older versions have only ms)
  double ms = 0, features_ms = 0, references_ms = 0, matching_ms = 0, pose_ms = 0;
  void Add(const std::string& name, const std::string& log_line);  // a line of a sequence's .log
};

struct LocalizeSummary {
  size_t sequences = 0;  // with queries localized by this run
  size_t queries = 0;    // localized (or tried) by this run
  size_t localized = 0;
  size_t failed = 0;  // could not be processed (unreadable input); not counted in localized
  size_t skipped = 0;  // sequences whose outputs were there at the start
  size_t threads = 1;
  CacheStats cache;    // the reference cache
  size_t cache_budget = 0;
  std::map<std::string, CameraSummary> cameras;
  // References that could not be loaded (an unreadable image or depth map, depth with NaN or
  // negative values, no pose ...), keyed by their image's path: the reason, and how many of this
  // run's queries retrieved them. The queries go on with their other references; the run is not ok.
  struct BadReference {
    std::string reason;
    size_t queries = 0;
  };
  std::map<std::filesystem::path, BadReference> bad_references;
  bool ok() const { return failed == 0 && bad_references.empty(); }
  // The `details` of `vircam localize --summary` (docs/cli.md).
  std::string DetailsJson() const;
};

LocalizeSummary LocalizeScene(const Loc360Scene& scene, const std::filesystem::path& out_dir,
                              const LocalizeOptions& options);

}  // namespace vircam
