#include "host/localize/localize.h"

#include <algorithm>
#include <chrono>
#include <cmath>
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
#include "host/io/npy.h"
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
  VerificationView view;  // only with pose verification
};

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// How the names of a pairs file resolve to the scene's images: relative to the scene root
// (`query_360/<seq>/image/<file>`, hloc run on the scene), or to the query / mapping folder
// (`<seq>/image/<file>`, hloc run on that folder); `image/` before the file is optional.
class NameResolver {
 public:
  // Adds an image; `group` is its folder below the scene root.
  void Add(const std::string& group, const std::string& seq, const std::string& file) {
    const std::string key = PairsImageKey(group + "/" + seq + "/" + file);
    by_root_.emplace(key, key);
    auto [it, inserted] = by_group_.emplace(PairsImageKey(seq + "/" + file), key);
    if (!inserted) it->second.clear();  // ambiguous
  }
  // The image's key (as Add made it) and the rule that found it (0 root, 1 folder); nullopt if none.
  std::optional<std::pair<std::string, int>> Resolve(const std::string& name) const {
    const std::string key = PairsImageKey(name);
    if (auto it = by_root_.find(key); it != by_root_.end()) return std::pair{it->second, 0};
    if (auto it = by_group_.find(key); it != by_group_.end() && !it->second.empty()) return std::pair{it->second, 1};
    return std::nullopt;
  }

 private:
  std::unordered_map<std::string, std::string> by_root_, by_group_;
};

double DefaultDepthScale(const std::string& format) { return format == "png" ? 0.001 : 1.0; }

}  // namespace

void LocalizeOptions::Check() const {
  if (pairs.empty()) throw std::invalid_argument("localize: give at least one retrieval pairs file (--pairs)");
  if (top_k < 1) throw std::invalid_argument("localize: top-k must be >= 1");
  if (!(ratio > 0 && ratio <= 1)) throw std::invalid_argument("localize: ratio must be in (0, 1]");
  if (!(threshold_px > 0)) throw std::invalid_argument("localize: the pixel threshold must be positive");
  if (hloc_features.empty() != hloc_matches.empty())
    throw std::invalid_argument("localize: give both hloc files (--features and --matches) or neither");
  if (depth_format != "exr" && depth_format != "png" && depth_format != "npy")
    throw std::invalid_argument("localize: depth format \"" + depth_format + "\": use exr, png (16-bit) or npy");
  if (!(depth_scale >= 0) || !std::isfinite(depth_scale)) throw std::invalid_argument("localize: the depth scale must be positive");
  reference_features.Check();
  query_features.Check();
  depth.Check();
  verify.Check();
}

LocalizeSummary LocalizeScene(const Loc360Scene& scene, const fs::path& out_dir, const LocalizeOptions& options) {
  options.Check();
  for (const std::string& c : options.cameras)
    if (c != "360" && !scene.cameras.count(c))
      throw std::invalid_argument("localize: no camera " + c + ": no camera file " + (scene.root / "camera_config" / (c + ".yaml")).string());
  RetrievalPairs pairs;
  for (const auto& p : options.pairs) pairs.Append(ReadPairs(p));
  // Every name of the pairs must be an image of the scene (a file made for another layout would
  // otherwise localize nothing, silently).
  NameResolver query_names, reference_names;
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Query360))
    for (const std::string& img : seq->images) query_names.Add(seq->group, seq->name, img);
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::QueryCamera))
    for (const std::string& img : seq->images) query_names.Add(seq->group, seq->name, img);
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Mapping))
    for (const std::string& img : seq->images) reference_names.Add(seq->group, seq->name, img);
  struct QueryPairs {
    std::string name;  // as the pairs file spells it (hloc's image name)
    const std::vector<std::string>* references;
    std::vector<std::string> reference_keys;  // resolved
  };
  std::unordered_map<std::string, QueryPairs> pairs_by_key;
  size_t rule_count[2] = {0, 0};
  for (const auto& [q, refs] : pairs.references) {
    const std::vector<std::string>& where = pairs.origins[q];
    auto bad = [&](size_t i, const std::string& what, const std::string& name, const std::string& example) {
      return std::runtime_error((i < where.size() ? where[i] : std::string("pairs")) + ": " + what + " " + name + " is no " + what +
                                " image of " + scene.root.string() +
                                " (names must be relative to the scene root, e.g. " + example + ", or to its " +
                                (what == "query" ? "query_<camera>" : "mapping") + " folder, as hloc names them when run there)");
    };
    const auto qr = query_names.Resolve(q);
    if (!qr) throw bad(0, "query", q, "query_360/daytime_360_1/image/00012.jpg");
    QueryPairs& entry = pairs_by_key[qr->first];
    entry = {q, &refs, {}};
    ++rule_count[qr->second];
    for (size_t i = 0; i < refs.size(); ++i) {
      const auto rr = reference_names.Resolve(refs[i]);
      if (!rr) throw bad(i, "reference", refs[i], "mapping/daytime_360_0/image/00340.jpg");
      entry.reference_keys.push_back(rr->first);
      ++rule_count[rr->second];
    }
  }
  if (options.on_sequence && !pairs.queries.empty())
    options.on_sequence("pairs: " + std::to_string(pairs.queries.size()) + " queries; names resolved relative to the scene root: " +
                        std::to_string(rule_count[0]) + ", relative to the query / mapping folder: " + std::to_string(rule_count[1]));
  std::optional<HlocFeatureFile> hloc_features;
  std::optional<HlocMatchFile> hloc_matches;
  if (!options.hloc_features.empty()) {
    hloc_features.emplace(options.hloc_features);
    hloc_matches.emplace(options.hloc_matches);
  }
  // Keypoints are in the pixels of the image hloc read; a features file made from another size of
  // the image (a resized copy) would put every keypoint in the wrong place.
  auto hloc_read = [&](const std::string& name, const Image& image) {
    auto f = hloc_features->Read(name);
    if (!f) throw std::runtime_error(options.hloc_features.string() + ": no features of " + name);
    if (const auto size = hloc_features->ImageSize(name); size && ((*size)[0] != image.width || (*size)[1] != image.height))
      throw std::runtime_error(options.hloc_features.string() + ": " + name + "/image_size: " + std::to_string((*size)[0]) + "x" +
                               std::to_string((*size)[1]) + ", but the image is " + std::to_string(image.width) + "x" +
                               std::to_string(image.height) + " (features of another copy of it?)");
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
    ref->features = hloc_features ? hloc_read(pairs_name, img) : ExtractFeatures(img, options.reference_features);
    fs::path depth_dir = r.sequence->dir / "depth";
    if (!options.depth_dir.empty()) {
      std::string d = options.depth_dir;
      for (size_t at; (at = d.find("{seq}")) != std::string::npos;) d.replace(at, 5, r.sequence->name);
      depth_dir = d;
    }
    const fs::path depth_path = depth_dir / (fs::path(r.image).stem().string() + "." + options.depth_format);
    if (!fs::exists(depth_path))
      throw std::runtime_error(depth_path.string() + ": no depth map. Make the references' depth from the scene mesh: vircam depth --scene MESH " +
                               "--camera 360 --poses " + r.sequence->camera_pose_json->string() + " --out " + (r.sequence->dir / "depth").string() +
                               " (or name yours: --depth-dir, --depth-format exr|png|npy, --depth-scale)");
    const double scale = options.depth_scale > 0 ? options.depth_scale : DefaultDepthScale(options.depth_format);
    if (options.depth_format == "npy") {
      ref->depth = ReadNpyAsFloatImage(depth_path);
    } else {
      ref->depth = ReadImage(depth_path);
      const PixelType want = options.depth_format == "png" ? PixelType::U16 : PixelType::F32;
      if (ref->depth.channels != 1 || ref->depth.type != want)
        throw std::runtime_error(depth_path.string() + ": a depth map must be one " + (want == PixelType::U16 ? "16-bit" : "float") + " channel");
      if (want == PixelType::U16) {
        Image f(ref->depth.width, ref->depth.height, 1, PixelType::F32);
        for (int y = 0; y < f.height; ++y)
          for (int x = 0; x < f.width; ++x) f.at<float>(x, y, 0) = float(ref->depth.at<uint16_t>(x, y, 0));
        ref->depth = std::move(f);
      }
    }
    if (scale != 1.0)
      for (int y = 0; y < ref->depth.height; ++y)
        for (int x = 0; x < ref->depth.width; ++x) ref->depth.at<float>(x, y, 0) = float(ref->depth.at<float>(x, y, 0) * scale);

    if (options.verify.candidates > 1)
      ref->view = MakeVerificationView(img, ref->camera, ref->cam_from_world, ref->depth, options.verify);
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
  std::vector<const Loc360Sequence*> all_chosen;  // before the job's shard and resume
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
    all_chosen = chosen;
    seqs = std::move(chosen);
  }
  {
    // Pairs that name none of the queries to run would localize nothing and exit 0.
    size_t with_pairs = 0, total = 0;
    for (const Loc360Sequence* seq : all_chosen)
      for (const std::string& name : seq->images) {
        ++total;
        with_pairs += pairs_by_key.count(PairsImageKey(seq->group + "/" + seq->name + "/" + name));
      }
    if (total > 0 && with_pairs == 0) {
      std::string files;
      for (const auto& p : options.pairs) files += (files.empty() ? "" : ", ") + p.string();
      throw std::runtime_error(files + ": none of the " + std::to_string(total) + " query images to localize is in the pairs (" +
                               std::to_string(pairs.queries.size()) + " queries there)");
    }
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
        if (seq->camera != "360" && !scene.cameras.count(seq->camera))
          throw std::runtime_error((scene.root / "camera_config" / (seq->camera + ".yaml")).string() + ": no camera file for " + seq->group +
                                   "/" + seq->name + " (360Loc's form: imgw imgh fx fy cx cy, + xi alpha for Double Sphere)");
        const Camera camera = seq->camera == "360" ? Camera::Equirect(img.width, img.height) : scene.cameras.at(seq->camera);
        if (camera.width() != img.width || camera.height() != img.height)
          throw std::runtime_error((seq->image_dir / name).string() + ": image is " + std::to_string(img.width) + "x" +
                                   std::to_string(img.height) + " but camera " + seq->camera + " is " +
                                   std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
        auto it = pairs_by_key.find(PairsImageKey(seq->group + "/" + seq->name + "/" + name));
        if (it == pairs_by_key.end()) {
          status = "no-pairs";
        } else {
          const Features f = hloc_features ? hloc_read(it->second.name, img) : ExtractFeatures(img, options.query_features);
          std::vector<const VerificationView*> views;
          for (size_t ri = 0; ri < it->second.references->size(); ++ri) {
            if (int(used) >= options.top_k) break;
            const std::string& ref_name = (*it->second.references)[ri];
            auto r = references.find(it->second.reference_keys[ri]);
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
            views.push_back(&ref.view);
            ++used;
          }
          PoseSolverOptions solver = options.solver;
          solver.threshold_deg = AngularThresholdDeg(camera, options.threshold_px);
          const auto sol = EstimateQueryPose(corr, solver, options.verify, img, camera, views);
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
  if (!options.hloc_results.empty()) {
    PoseList all;
    for (const Loc360Sequence* seq : all_chosen) {
      const fs::path file = out_dir / seq->group / (seq->name + ".txt");
      if (!fs::is_regular_file(file)) continue;  // another shard's, not written yet
      for (NamedPose& p : ReadPoses(file, PoseFormat::Hloc)) all.push_back({seq->group + "/" + seq->name + "/image/" + p.name, p.pose});
    }
    if (options.hloc_results.has_parent_path()) fs::create_directories(options.hloc_results.parent_path());
    WritePoses(options.hloc_results, all, PoseFormat::Hloc);
  }
  return summary;
}

}  // namespace vircam
