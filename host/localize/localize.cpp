#include "host/localize/localize.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <unordered_map>

#include "host/io/atomic_file.h"
#include "host/dataset/pairs.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "host/localize/hloc_import.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

struct Reference {
  const Loc360Sequence* sequence = nullptr;
  std::string image;  // file name in image/
};

// A reference made ready for matching: loaded once, on first use.
struct LoadedReference {
  Camera camera = Camera::Equirect(2, 1);
  Pose cam_from_world;
  Features features;
  Image depth;
};

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

void LocalizeOptions::Check() const {
  if (pairs.empty()) throw std::invalid_argument("localize: give at least one retrieval pairs file (--pairs)");
  if (top_k < 1) throw std::invalid_argument("localize: top-k must be >= 1");
  if (!(ratio > 0 && ratio <= 1)) throw std::invalid_argument("localize: ratio must be in (0, 1]");
  if (!(threshold_px > 0)) throw std::invalid_argument("localize: the pixel threshold must be positive");
  if (hloc_features.empty() != hloc_matches.empty())
    throw std::invalid_argument("localize: give both hloc files (--features and --matches) or neither");
  reference_features.Check();
  query_features.Check();
  depth.Check();
}

LocalizeSummary LocalizeScene(const Loc360Scene& scene, const fs::path& out_dir, const LocalizeOptions& options) {
  options.Check();
  for (const std::string& c : options.cameras)
    if (c != "360" && !scene.cameras.count(c))
      throw std::invalid_argument("localize: no camera " + c + " in " + (scene.root / "camera_config").string());
  RetrievalPairs pairs;
  for (const auto& p : options.pairs) pairs.Append(ReadPairs(p));
  struct QueryPairs {
    std::string name;  // as the pairs file spells it (hloc's image name)
    const std::vector<std::string>* references;
  };
  std::unordered_map<std::string, QueryPairs> pairs_by_key;
  for (const auto& [q, refs] : pairs.references) pairs_by_key[PairsImageKey(q)] = {q, &refs};
  std::optional<HlocFeatureFile> hloc_features;
  std::optional<HlocMatchFile> hloc_matches;
  if (!options.hloc_features.empty()) {
    hloc_features.emplace(options.hloc_features);
    hloc_matches.emplace(options.hloc_matches);
  }
  auto hloc_read = [&](const std::string& name) {
    auto f = hloc_features->Read(name);
    if (!f) throw std::runtime_error(options.hloc_features.string() + ": no features of " + name);
    return std::move(*f);
  };

  std::unordered_map<std::string, Reference> references;
  std::map<const Loc360Sequence*, std::unordered_map<std::string, Pose>> reference_poses;
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Mapping))
    for (const std::string& img : seq->images) references[PairsImageKey(seq->group + "/" + seq->name + "/" + img)] = {seq, img};
  std::unordered_map<std::string, std::unique_ptr<LoadedReference>> loaded;
  auto load = [&](const Reference& r, const std::string& pairs_name) -> const LoadedReference& {
    const std::string key = r.sequence->group + "/" + r.sequence->name + "/" + r.image;
    if (auto it = loaded.find(key); it != loaded.end()) return *it->second;
    auto& poses = reference_poses[r.sequence];
    if (poses.empty()) {
      if (!r.sequence->camera_pose_json) throw std::runtime_error(r.sequence->dir.string() + ": no camera_pose.json");
      for (const NamedPose& p : ReadPoses(*r.sequence->camera_pose_json, PoseFormat::Loc360Json)) poses.emplace(p.name, p.pose);
    }
    auto pose = poses.find(r.image);
    if (pose == poses.end())
      throw std::runtime_error(r.sequence->camera_pose_json->string() + ": no pose for " + r.image);
    auto ref = std::make_unique<LoadedReference>();
    const Image img = ReadImage(r.sequence->image_dir / r.image);
    ref->camera = Camera::Equirect(img.width, img.height);
    ref->cam_from_world = pose->second;
    ref->features = hloc_features ? hloc_read(pairs_name) : ExtractFeatures(img, options.reference_features);
    const fs::path depth_path = r.sequence->dir / "depth" / (fs::path(r.image).stem().string() + ".exr");
    ref->depth = ReadImage(depth_path);
    if (ref->depth.channels != 1 || ref->depth.type != PixelType::F32)
      throw std::runtime_error(depth_path.string() + ": a depth map must be one float channel");
    return *(loaded[key] = std::move(ref));
  };

  LocalizeSummary summary;
  std::vector<const Loc360Sequence*> seqs = scene.Find(Loc360Kind::Query360);
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) seqs.push_back(s);
  auto outputs_of = [&](const Loc360Sequence& seq) {
    const fs::path base = out_dir / seq.group / seq.name;
    return std::vector<fs::path>{fs::path(base.string() + ".txt"), out_dir / "360loc" / seq.group / (seq.name + ".txt"),
                                 fs::path(base.string() + ".log")};
  };
  {
    std::vector<const Loc360Sequence*> chosen;
    for (const Loc360Sequence* seq : seqs)
      if ((options.cameras.empty() ||
           std::find(options.cameras.begin(), options.cameras.end(), seq->camera) != options.cameras.end()) &&
          !seq->images.empty())
        chosen.push_back(seq);
    if (options.job) {
      std::vector<JobItem> items;
      for (const Loc360Sequence* seq : chosen) items.push_back({seq->group + "/" + seq->name, outputs_of(*seq)});
      std::vector<const Loc360Sequence*> todo;
      for (size_t i : options.job->Plan(items)) todo.push_back(chosen[i]);
      summary.skipped = chosen.size() - todo.size();
      chosen = std::move(todo);
    }
    seqs = std::move(chosen);
  }
  for (const Loc360Sequence* seq : seqs) {
    ++summary.sequences;
    PoseList results;
    std::string log = "# name references matches correspondences inliers ms status\n";
    size_t seq_localized = 0, seq_failed = 0;
    for (const std::string& name : seq->images) {
      ++summary.queries;
      const auto t0 = std::chrono::steady_clock::now();
      size_t used = 0, matches = 0, inliers = 0;
      Correspondences2D3D corr;
      std::string status = "ok";
      try {
        const Image img = ReadImage(seq->image_dir / name);
        const Camera camera = seq->camera == "360" ? Camera::Equirect(img.width, img.height) : scene.cameras.at(seq->camera);
        if (camera.width() != img.width || camera.height() != img.height)
          throw std::runtime_error((seq->image_dir / name).string() + ": image is " + std::to_string(img.width) + "x" +
                                   std::to_string(img.height) + " but camera " + seq->camera + " is " +
                                   std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
        auto it = pairs_by_key.find(PairsImageKey(seq->group + "/" + seq->name + "/" + name));
        if (it == pairs_by_key.end()) {
          status = "no-pairs";
        } else {
          const Features f = hloc_features ? hloc_read(it->second.name) : ExtractFeatures(img, options.query_features);
          for (const std::string& ref_name : *it->second.references) {
            if (int(used) >= options.top_k) break;
            auto r = references.find(PairsImageKey(ref_name));
            if (r == references.end()) throw std::runtime_error("pairs: reference " + ref_name + " is not a mapping image");
            const LoadedReference& ref = load(r->second, ref_name);
            std::vector<Match> m;
            if (hloc_matches) {
              auto hm = hloc_matches->Read(it->second.name, ref_name, f.size(), ref.features.size());
              if (!hm) throw std::runtime_error(options.hloc_matches.string() + ": no matches of " + HlocPairKey(it->second.name, ref_name));
              m = std::move(*hm);
            } else {
              m = MatchFeatures(f, ref.features, options.ratio);
            }
            matches += m.size();
            AddCorrespondences(camera, f, ref.camera, ref.cam_from_world, ref.features, ref.depth, m, corr, options.depth);
            ++used;
          }
          PoseSolverOptions solver = options.solver;
          solver.threshold_deg = AngularThresholdDeg(camera, options.threshold_px);
          const auto sol = SolveAbsolutePose(corr.bearings_in_cam, corr.points_in_world, solver);
          if (sol) {
            inliers = sol->inliers.size();
            results.push_back({name, sol->cam_from_world});
            ++seq_localized;
          } else {
            status = "no-pose";
          }
        }
      } catch (const std::exception& e) {
        status = std::string("error: ") + e.what();
        ++seq_failed;
      }
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      log += name + " " + std::to_string(used) + " " + std::to_string(matches) + " " + std::to_string(corr.points_in_world.size()) +
             " " + std::to_string(inliers) + " " + Fixed(ms, 1) + " " + status + "\n";
    }
    const fs::path base = out_dir / seq->group / seq->name;
    fs::create_directories(base.parent_path());
    WritePoses(fs::path(base.string() + ".txt"), results, PoseFormat::Hloc);
    const fs::path loc360 = out_dir / "360loc" / seq->group / (seq->name + ".txt");
    fs::create_directories(loc360.parent_path());
    WritePoses(loc360, results, PoseFormat::Loc360Txt);
    WriteFileAtomic(fs::path(base.string() + ".log"), std::as_bytes(std::span(log.data(), log.size())));
    summary.localized += seq_localized;
    summary.failed += seq_failed;
    if (options.job) {
      if (seq_failed == 0) options.job->Written();
      else options.job->Fail({fs::path(base.string() + ".log"), std::to_string(seq_failed) + " of its queries could not be processed (the log says why)"});
      options.job->Progress(summary.sequences, seqs.size());
    }
    if (options.on_sequence)
      options.on_sequence(seq->group + "/" + seq->name + ": " + std::to_string(seq->images.size()) + " queries, " +
                          std::to_string(seq_localized) + " localized, " + std::to_string(seq_failed) + " failed");
  }
  return summary;
}

}  // namespace vircam
