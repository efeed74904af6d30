#pragma once
// The 360Loc benchmark's metrics (docs/formats.md, "Evaluation report"):
//
//   rotation error     arccos((tr(R_gtᵀ R) − 1) / 2), in degrees (computed as the angle of the
//                      relative quaternion, which is the same number without arccos' loss of
//                      precision near 0)
//   translation error  |c_gt − c|, the distance between the camera centres, in metres
//   accuracy           the fraction of queries with translation ≤ t AND rotation ≤ r, for
//                      (0.25 m, 2°), (0.5 m, 5°), (5 m, 10°); an error equal to a threshold counts
//                      as within; a query without an estimated pose counts as failed
//   medians            of the translation and of the rotation errors over all queries, a failed
//                      query counting as +infinity (so a median is infinite when half failed);
//                      even counts average the two middle values
//   Recall@k           the fraction of queries with at least one of their top-k retrieved
//                      references within d metres of the query's true centre
//   Precision@k        the mean over queries of (references within d among the top k) / k
//                      (a query with fewer than k references still divides by k)
// d is 5 m for 360Loc's concourse, 10 m for its other scenes (configurable). Everything is given
// per query camera and per time of day ("day", "night", and "all"), from the sequence names.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/dataset/loc360.h"
#include "host/dataset/pairs.h"
#include "host/dataset/pose.h"

namespace vircam {

struct PoseError {
  double translation_m = 0;
  double rotation_deg = 0;
};
PoseError ComputePoseError(const Pose& gt, const Pose& estimate);

struct AccuracyThreshold {
  double translation_m = 0;
  double rotation_deg = 0;
  bool Contains(const PoseError& e) const { return e.translation_m <= translation_m && e.rotation_deg <= rotation_deg; }
};
// (0.25 m, 2°), (0.5 m, 5°), (5 m, 10°).
std::vector<AccuracyThreshold> Loc360Thresholds();

// 5 for a scene whose folder name contains "concourse" (any case), else 10.
double Loc360RetrievalDistance(const std::filesystem::path& scene_root);

// One query's outcome, the unit everything is summarised from.
struct QueryOutcome {
  std::string group;     // "query_pinhole"
  std::string sequence;  // "daytime_pinhole_1"
  std::string name;      // as in camera_pose.json: "00012.jpg"
  std::string camera;    // "pinhole"
  TimeOfDay time = TimeOfDay::Day;
  Eigen::Vector3d gt_center = Eigen::Vector3d::Zero();
  std::optional<PoseError> error;  // nullopt: no pose was estimated (failed)
  // Retrieval, when pairs were given: for each of the query's ranked references, whether it lies
  // within the distance threshold (nullopt: the query is not in the pairs).
  std::optional<std::vector<bool>> retrieved_within;
};

struct RetrievalMetrics {
  size_t queries = 0;  // queries of the group (those missing from the pairs count as misses)
  std::vector<int> ks;
  std::vector<double> recall;     // per k
  std::vector<double> precision;  // per k
};

struct GroupMetrics {
  std::string camera;
  std::string time;  // "day", "night" or "all"
  size_t queries = 0;
  size_t localized = 0;                       // queries with a pose
  std::vector<double> accuracy;               // per threshold, fraction in [0, 1]
  double median_translation_m = 0;            // +infinity when at least half failed
  double median_rotation_deg = 0;
  std::optional<RetrievalMetrics> retrieval;  // when any query of the group is in the pairs
  // Sorted errors of the localized queries, for the cumulative plots (not in metrics.json).
  std::vector<double> translation_errors_m, rotation_errors_deg;
};

struct EvalOptions {
  std::vector<AccuracyThreshold> thresholds = Loc360Thresholds();
  std::vector<int> ks = {1, 5, 10};             // Recall@k / Precision@k
  std::optional<double> retrieval_distance_m;   // default Loc360RetrievalDistance(scene)
  std::vector<std::filesystem::path> pairs;     // hloc pairs files (optional)
  // The results files' form: Hloc and Loc360Txt read <group>/<sequence>.txt, Loc360Json
  // <group>/<sequence>.json (360Loc's camera_pose.json form).
  PoseFormat results_format = PoseFormat::Hloc;
  void Check() const;                           // throws std::invalid_argument
};

// The median of `v` (copied), with +infinity allowed; NaN for an empty vector.
double Median(std::vector<double> v);

// Groups by (camera, time) and (camera, "all"), cameras in name order with "360" first.
std::vector<GroupMetrics> SummarizeOutcomes(const std::vector<QueryOutcome>& outcomes, const EvalOptions& options);

struct EvalReport {
  std::string scene;  // the scene folder's name
  std::vector<AccuracyThreshold> thresholds;
  double retrieval_distance_m = 10;
  std::vector<QueryOutcome> outcomes;
  std::vector<GroupMetrics> groups;
  std::vector<std::string> results_files;  // the results files read, relative to the results folder
  std::vector<std::string> missing_results_files;  // query sequences with no results file
  size_t unknown_results = 0;     // result lines naming no ground-truth query of their sequence
  // Result entries whose numbers cannot be a pose (a NaN, a quaternion or matrix that is no
  // rotation; ReadPosesKeepingBad): (results file, "line 3 (\"a.jpg\"): why"). Their queries count
  // as not localized; the rest is evaluated.
  std::vector<std::pair<std::string, std::string>> bad_results;
  size_t unknown_references = 0;  // pair references naming no mapping image with a pose
};

// Ground truth from every query sequence's camera_pose.json (query_360 and query_<camera>),
// estimates from results_dir/<group>/<sequence>.txt (hloc or 360Loc txt) or .json (360Loc json),
// or, when results_dir is a file, from that one file for the whole scene (hloc's localize_sfm
// results; each name is the query's path below the scene root, or a tail of it that names one
// query: `query_pinhole/<seq>/image/<file>`, `<seq>/<file>`, `<file>`), reference centres from the mapping
// sequences' camera_pose.json. Throws std::runtime_error for an unreadable pose or pairs file,
// std::invalid_argument for bad options; a missing results file makes its queries failed; in a
// single file, a name that fits several queries is an error naming them.
EvalReport EvaluateScene(const Loc360Scene& scene, const std::filesystem::path& results_dir,
                         const EvalOptions& options);

}  // namespace vircam
