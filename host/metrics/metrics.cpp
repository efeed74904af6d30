#include "host/metrics/metrics.h"
#include "engine/core/names.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>

namespace vircam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Cameras in name order, with 360Loc's 360 first (the paper's tables start with it).
bool CameraBefore(const std::string& a, const std::string& b) {
  if ((a == "360") != (b == "360")) return a == "360";
  return a < b;
}

}  // namespace

PoseError ComputePoseError(const Pose& gt, const Pose& estimate) {
  PoseError e;
  e.translation_m = (gt.center_in_world() - estimate.center_in_world()).norm();
  // R_gtᵀ R as a quaternion; its angle 2·atan2(|v|, |w|) equals arccos((tr − 1)/2) exactly in real
  // arithmetic and keeps its precision for small angles, where arccos loses half the digits.
  const Eigen::Quaterniond d = gt.rotation.conjugate() * estimate.rotation;
  e.rotation_deg = 2.0 * std::atan2(d.vec().norm(), std::abs(d.w())) * 180.0 / M_PI;
  return e;
}

std::vector<AccuracyThreshold> Loc360Thresholds() { return {{0.25, 2.0}, {0.5, 5.0}, {5.0, 10.0}}; }

double Loc360RetrievalDistance(const std::filesystem::path& scene_root) {
  std::filesystem::path p = scene_root;
  if (p.filename().empty()) p = p.parent_path();  // "atrium/"
  return Lower(p.filename().string()).find("concourse") != std::string::npos ? 5.0 : 10.0;
}

void EvalOptions::Check() const {
  if (thresholds.empty()) throw std::invalid_argument("eval: no accuracy thresholds");
  for (const auto& t : thresholds)
    if (!(t.translation_m > 0) || !(t.rotation_deg > 0) || !std::isfinite(t.translation_m) || !std::isfinite(t.rotation_deg))
      throw std::invalid_argument("eval: thresholds must be positive and finite");
  for (int k : ks)
    if (k < 1) throw std::invalid_argument("eval: retrieval k must be >= 1, got " + std::to_string(k));
  if (retrieval_distance_m && !(*retrieval_distance_m > 0 && std::isfinite(*retrieval_distance_m)))
    throw std::invalid_argument("eval: the retrieval distance must be positive");
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  if (n % 2 == 1) return v[n / 2];
  const double a = v[n / 2 - 1], b = v[n / 2];
  return std::isinf(b) ? kInf : 0.5 * (a + b);
}

std::vector<GroupMetrics> SummarizeOutcomes(const std::vector<QueryOutcome>& outcomes, const EvalOptions& options) {
  options.Check();
  std::vector<std::string> cameras;
  for (const auto& o : outcomes)
    if (std::find(cameras.begin(), cameras.end(), o.camera) == cameras.end()) cameras.push_back(o.camera);
  std::sort(cameras.begin(), cameras.end(), CameraBefore);

  std::vector<GroupMetrics> groups;
  for (const std::string& camera : cameras) {
    for (const char* time : {"day", "night", "all"}) {
      std::vector<const QueryOutcome*> members;
      for (const auto& o : outcomes)
        if (o.camera == camera && (std::string_view(time) == "all" || TimeOfDayName(o.time) == time))
          members.push_back(&o);
      if (members.empty()) continue;
      GroupMetrics g;
      g.camera = camera;
      g.time = time;
      g.queries = members.size();
      g.accuracy.assign(options.thresholds.size(), 0.0);
      std::vector<double> et, er;
      bool any_pairs = false;
      for (const QueryOutcome* o : members) {
        if (o->retrieved_within) any_pairs = true;
        if (!o->error) {
          et.push_back(kInf);
          er.push_back(kInf);
          continue;
        }
        ++g.localized;
        et.push_back(o->error->translation_m);
        er.push_back(o->error->rotation_deg);
        g.translation_errors_m.push_back(o->error->translation_m);
        g.rotation_errors_deg.push_back(o->error->rotation_deg);
        for (size_t i = 0; i < options.thresholds.size(); ++i)
          if (options.thresholds[i].Contains(*o->error)) g.accuracy[i] += 1;
      }
      for (double& a : g.accuracy) a /= double(g.queries);
      g.median_translation_m = Median(et);
      g.median_rotation_deg = Median(er);
      std::sort(g.translation_errors_m.begin(), g.translation_errors_m.end());
      std::sort(g.rotation_errors_deg.begin(), g.rotation_errors_deg.end());
      if (any_pairs) {
        RetrievalMetrics r;
        r.queries = g.queries;
        r.ks = options.ks;
        r.recall.assign(r.ks.size(), 0.0);
        r.precision.assign(r.ks.size(), 0.0);
        for (const QueryOutcome* o : members) {
          if (!o->retrieved_within) continue;
          const std::vector<bool>& w = *o->retrieved_within;
          for (size_t i = 0; i < r.ks.size(); ++i) {
            const size_t k = size_t(r.ks[i]);
            const size_t hits = size_t(std::count(w.begin(), w.begin() + std::min(k, w.size()), true));
            if (hits > 0) r.recall[i] += 1;
            r.precision[i] += double(hits) / double(k);
          }
        }
        for (double& v : r.recall) v /= double(r.queries);
        for (double& v : r.precision) v /= double(r.queries);
        g.retrieval = std::move(r);
      }
      groups.push_back(std::move(g));
    }
  }
  return groups;
}

EvalReport EvaluateScene(const Loc360Scene& scene, const std::filesystem::path& results_dir,
                         const EvalOptions& options) {
  options.Check();
  EvalReport report;
  std::filesystem::path root = scene.root;
  if (root.filename().empty()) root = root.parent_path();
  report.scene = root.filename().string();
  report.thresholds = options.thresholds;
  report.retrieval_distance_m = options.retrieval_distance_m.value_or(Loc360RetrievalDistance(scene.root));

  // Reference centres by pairs key ("mapping/daytime_360_0/00012.jpg").
  std::unordered_map<std::string, Eigen::Vector3d> reference_centers;
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Mapping)) {
    if (!seq->camera_pose_json) continue;
    for (const NamedPose& p : ReadPoses(*seq->camera_pose_json, PoseFormat::Loc360Json))
      reference_centers[PairsImageKey(seq->group + "/" + seq->name + "/" + p.name)] = p.pose.center_in_world();
  }
  RetrievalPairs pairs;
  for (const auto& path : options.pairs) pairs.Append(ReadPairs(path));
  std::unordered_map<std::string, const std::vector<std::string>*> pairs_by_key;
  for (const auto& [q, refs] : pairs.references) pairs_by_key[PairsImageKey(q)] = &refs;

  std::vector<const Loc360Sequence*> query_seqs = scene.Find(Loc360Kind::Query360);
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) query_seqs.push_back(s);
  // One results file for the whole scene (hloc's localize_sfm output): each line's name is
  // resolved to the query whose path below the scene ends with it.
  const bool single_file = std::filesystem::is_regular_file(results_dir);
  std::map<const Loc360Sequence*, std::unordered_map<std::string, Pose>> single;
  if (single_file) {
    std::map<std::string, std::vector<std::pair<const Loc360Sequence*, std::string>>> by_suffix;
    for (const Loc360Sequence* seq : query_seqs) {
      if (!seq->camera_pose_json) continue;
      for (const NamedPose& g : ReadPoses(*seq->camera_pose_json, PoseFormat::Loc360Json))
        for (const std::string& k : {g.name, seq->name + "/" + g.name, seq->group + "/" + seq->name + "/" + g.name})
          by_suffix[PairsImageKey(k)].emplace_back(seq, g.name);
    }
    report.results_files.push_back(results_dir.filename().string());
    std::vector<std::string> bad;
    const PoseList results = ReadPosesKeepingBad(results_dir, options.results_format, bad);
    for (size_t i = 0; i < results.size(); ++i) {
      const NamedPose& p = results[i];
      if (!bad[i].empty()) {
        report.bad_results.emplace_back(results_dir.string(), bad[i]);
        continue;
      }
      auto it = by_suffix.find(PairsImageKey(p.name));
      if (it == by_suffix.end()) {
        ++report.unknown_results;
        continue;
      }
      if (it->second.size() > 1)
        throw std::runtime_error(results_dir.string() + ": " + p.name + " names " + std::to_string(it->second.size()) + " queries (" +
                                 it->second[0].first->group + "/" + it->second[0].first->name + ", " + it->second[1].first->group + "/" +
                                 it->second[1].first->name + ", ...): give the names with their folders, e.g. " +
                                 it->second[0].first->group + "/" + it->second[0].first->name + "/image/" + it->second[0].second +
                                 " (hloc's localize_sfm writes only the file name)");
      if (!single[it->second[0].first].emplace(it->second[0].second, p.pose).second)
        throw std::runtime_error(results_dir.string() + ": " + p.name + ": a second pose for the same query");
    }
  }
  for (const Loc360Sequence* seq : query_seqs) {
    if (!seq->camera_pose_json) continue;
    const PoseList gt = ReadPoses(*seq->camera_pose_json, PoseFormat::Loc360Json);
    const std::filesystem::path rel =
        std::filesystem::path(seq->group) / (seq->name + (options.results_format == PoseFormat::Loc360Json ? ".json" : ".txt"));
    std::unordered_map<std::string, Pose> estimates;
    if (single_file) {
      estimates = std::move(single[seq]);
    } else if (std::filesystem::is_regular_file(results_dir / rel)) {
      report.results_files.push_back(rel.generic_string());
      std::vector<std::string> bad;
      const PoseList results = ReadPosesKeepingBad(results_dir / rel, options.results_format, bad);
      for (size_t i = 0; i < results.size(); ++i) {
        if (bad[i].empty()) {
          estimates.emplace(results[i].name, results[i].pose);
        } else {
          report.bad_results.emplace_back((results_dir / rel).string(), bad[i]);
        }
      }
    } else {
      report.missing_results_files.push_back(rel.generic_string());
    }
    size_t matched = 0;
    for (const NamedPose& g : gt) {
      QueryOutcome o;
      o.group = seq->group;
      o.sequence = seq->name;
      o.name = g.name;
      o.camera = seq->camera;
      o.time = seq->time;
      o.gt_center = g.pose.center_in_world();
      if (auto it = estimates.find(g.name); it != estimates.end()) {
        o.error = ComputePoseError(g.pose, it->second);
        ++matched;
      }
      if (auto it = pairs_by_key.find(PairsImageKey(seq->group + "/" + seq->name + "/" + g.name));
          it != pairs_by_key.end()) {
        std::vector<bool> within;
        for (const std::string& ref : *it->second) {
          auto c = reference_centers.find(PairsImageKey(ref));
          if (c == reference_centers.end()) {
            ++report.unknown_references;
            within.push_back(false);
          } else {
            within.push_back((c->second - o.gt_center).norm() <= report.retrieval_distance_m);
          }
        }
        o.retrieved_within = std::move(within);
      }
      report.outcomes.push_back(std::move(o));
    }
    report.unknown_results += estimates.size() - matched;
  }
  EvalOptions o = options;
  report.groups = SummarizeOutcomes(report.outcomes, o);
  return report;
}

}  // namespace vircam
