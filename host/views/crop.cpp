// vircam crop: 360Loc's crop queries rendered from their 360° frames (host/views/crop.h).
#include "host/views/crop.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>

#include "engine/gpu/context.h"
#include "engine/core/camera_file.h"
#include "host/dataset/pose.h"
#include "host/views/query_sampling.h"
#include "host/io/atomic_file.h"
#include "host/io/image_io.h"
#include "engine/core/names.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// "a/b/frame_001_0.jpg" -> "frame_001_0"; a name without an image extension is kept whole.
std::string StemOf(const std::string& name) {
  fs::path p = fs::path(name).filename();
  return HasImageExtension(p) ? p.stem().string() : p.string();
}

// One pose file, entry by entry: a malformed entry fails alone (its error is in `bad`, by stem);
// a file that cannot be read or is not a json object throws std::runtime_error.
struct PoseEntries {
  std::vector<std::pair<std::string, Pose>> good;   // (stem, pose), file order
  std::vector<std::pair<std::string, std::string>> bad;  // (stem, reason)
};

PoseEntries ReadPoseEntries(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open");
  std::stringstream text;
  text << in.rdbuf();
  Json doc;
  try {
    doc = Json::parse(text.str());
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("not valid json: ") + e.what());
  }
  if (!doc.is_object()) throw std::runtime_error("expected a json object (name -> 4x4 camera-to-world)");
  PoseEntries out;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    Json one = Json::object();
    one[it.key()] = it.value();
    try {
      PoseList p = PosesFromText(one.dump(), PoseFormat::Loc360Json, path.string());
      out.good.emplace_back(StemOf(it.key()), p.at(0).pose);
    } catch (const std::exception& e) {
      std::string reason = e.what();
      const std::string prefix = path.string() + ": ";
      if (reason.rfind(prefix, 0) == 0) reason = reason.substr(prefix.size());  // the file is named once
      out.bad.emplace_back(StemOf(it.key()), reason);
    }
  }
  return out;
}

// The query_360 sequence name of a crop sequence: daytime_pinhole_1 -> daytime_360_1.
std::string Seq360Name(const Loc360Sequence& s) {
  return std::string(s.time == TimeOfDay::Day ? "daytime" : "nighttime") + "_360_" + std::to_string(s.index);
}

// A failure found while planning, reported only by the shard that owns it.
struct PlanFailure {
  fs::path file;
  std::string reason;
  std::vector<size_t> seqs;  // the sequence of each crop it fails
};

struct PlannedCrop {
  size_t seq;  // index into summary.sequences
  const Camera* camera;
  Mat3 frame_from_crop;
  fs::path out;
};

// One 360° frame: a work item of the shards.
struct Frame {
  std::optional<fs::path> image;
  std::optional<Pose> pose;
  std::string pose_error;  // why its pose entry was rejected, if it was
  std::vector<PlannedCrop> crops;
  std::vector<PlanFailure> failures;
};

void CheckOptions(const CropOptions& o) {
  WriteOptions{o.jpeg_quality}.Check();
  if (o.sample.count < 0) throw std::invalid_argument("--sample must be >= 0");
  if (o.sample.count > 0) {
    o.sample.distribution.Check();
    if (o.sample.out.empty()) throw std::invalid_argument("--sample needs --out DIR (the new scene's root)");
  }
  o.stream.Check();
  const std::string ext = Lower(o.extension);
  const char* ok[] = {"jpg", "jpeg", "png", "tif", "tiff"};
  if (std::find(std::begin(ok), std::end(ok), ext) == std::end(ok))
    throw std::invalid_argument("output extension '" + o.extension + "': expected jpg, jpeg, png, tif or tiff");
}

// The shipped crops: every entry of every chosen query_<cam> sequence's camera_pose.json.
void PlanShippedCrops(const Loc360Scene& scene, const CropOptions& options, CropSummary& summary,
                      std::vector<Frame>& all_frames, std::vector<PlanFailure>& unowned) {
  // The crop sequences chosen, in scene order.
  std::vector<const Loc360Sequence*> seqs;
  {
    std::set<std::string> found;
    for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) found.insert(s->camera);
    for (const std::string& c : options.cameras)
      if (!found.count(c)) {
        std::string list;
        for (const auto& f : found) list += (list.empty() ? "" : ", ") + f;
        throw std::invalid_argument("--cameras: no query_" + c + "/ sequence in " + scene.root.string() +
                                    " (found: " + (list.empty() ? "none" : list) + ")");
      }
    for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera))
      if (options.cameras.empty() ||
          std::find(options.cameras.begin(), options.cameras.end(), s->camera) != options.cameras.end())
        seqs.push_back(s);
  }

  for (const Loc360Sequence* s : seqs) summary.sequences.push_back({s->group, s->name});

  auto fail_unowned = [&](const fs::path& file, const std::string& reason, std::vector<size_t> seqs) {
    unowned.push_back({file, reason, std::move(seqs)});
  };

  // Crop sequences grouped by their query_360 sequence, so that one decode feeds all cameras.
  std::map<std::string, std::vector<size_t>> by_360;
  for (size_t i = 0; i < seqs.size(); ++i) by_360[Seq360Name(*seqs[i])].push_back(i);

  // Every frame of every query_360 sequence used, in (sequence, frame name) order.
  for (const auto& [name360, members] : by_360) {
    const Loc360Sequence* seq360 = nullptr;
    for (const Loc360Sequence* s : scene.Find(Loc360Kind::Query360))
      if (s->name == name360) seq360 = s;
    const fs::path dir360 = scene.root / "query_360" / name360;

    // The frames: images and poses of the query_360 sequence, by stem.
    std::map<std::string, Frame> frames;
    std::optional<std::string> frames_error;  // why the whole query_360 sequence is unusable
    fs::path frames_error_file = dir360;
    if (seq360 == nullptr) {
      frames_error = "no such sequence (needed by query_" + seqs[members[0]]->camera + "/" + seqs[members[0]]->name + ")";
    } else {
      for (const std::string& f : seq360->images) {
        Frame& fr = frames[StemOf(f)];
        if (!fr.image) fr.image = seq360->image_dir / f;
      }
      if (!seq360->camera_pose_json) {
        frames_error = "no camera_pose.json (the 360° frames' poses)";
        frames_error_file = seq360->dir / "camera_pose.json";
      } else {
        try {
          PoseEntries e = ReadPoseEntries(*seq360->camera_pose_json);
          for (auto& [stem, pose] : e.good) frames[stem].pose = pose;
          for (auto& [stem, reason] : e.bad) frames[stem].pose_error = reason;
        } catch (const std::exception& ex) {
          frames_error = ex.what();
          frames_error_file = *seq360->camera_pose_json;
        }
      }
    }

    // Every crop of every member sequence onto its frame.
    for (size_t si : members) {
      const Loc360Sequence& s = *seqs[si];
      if (!s.camera_pose_json) continue;  // nothing to render
      PoseEntries crops;
      try {
        crops = ReadPoseEntries(*s.camera_pose_json);
      } catch (const std::exception& ex) {
        fail_unowned(*s.camera_pose_json, ex.what(), {si});
        continue;
      }
      for (auto& [stem, reason] : crops.bad) fail_unowned(*s.camera_pose_json, reason, {si});
      const size_t n = crops.good.size();
      auto cam = scene.cameras.find(s.camera);
      if (cam == scene.cameras.end()) {
        if (auto bad = scene.camera_errors.find(s.camera); bad != scene.camera_errors.end())
          fail_unowned(bad->second.file, bad->second.reason, std::vector<size_t>(n, si));
        else
          fail_unowned(scene.root / "camera_config" / (s.camera + ".yaml"),
                       "no such camera file (needed by " + s.group + "/" + s.name + ")", std::vector<size_t>(n, si));
        continue;
      }
      if (frames_error) {
        fail_unowned(frames_error_file, *frames_error, std::vector<size_t>(n, si));
        continue;
      }
      for (auto& [stem, crop_pose] : crops.good) {
        // The longest frame stem F with stem = F + "_" + suffix.
        Frame* frame = nullptr;
        size_t best = 0;
        for (auto& [fstem, fr] : frames)
          if (stem.size() > fstem.size() + 1 && stem.compare(0, fstem.size(), fstem) == 0 &&
              stem[fstem.size()] == '_' && (frame == nullptr || fstem.size() > best)) {
            best = fstem.size();
            frame = &fr;
          }
        const std::string crop_where = s.group + "/" + s.name + " crop " + stem;
        if (frame == nullptr) {
          fail_unowned(*s.camera_pose_json, "crop " + stem + ": no 360° frame in query_360/" + name360 + " whose name it starts with", {si});
          continue;
        }
        const std::string fstem = stem.substr(0, best);
        if (!frame->image) {
          frame->failures.push_back({dir360 / "image" / (fstem + ".jpg"), "missing 360° frame image (needed by " + crop_where + ")", {si}});
          continue;
        }
        if (!frame->pose) {
          frame->failures.push_back(
              {*seq360->camera_pose_json,
               "frame " + fstem + ": " + (frame->pose_error.empty() ? "no pose" : "malformed pose: " + frame->pose_error) +
                   " (needed by " + crop_where + ")",
               {si}});
          continue;
        }
        // frame_from_crop = R_wc(frame)^T R_wc(crop) = R_cw(frame) R_wc(crop).
        const Mat3 frame_from_crop = frame->pose->rotation.toRotationMatrix() * crop_pose.rotation.toRotationMatrix().transpose();
        frame->crops.push_back({si, &cam->second, frame_from_crop, s.dir / "image" / (stem + "." + options.extension)});
      }
    }
    for (auto& [fstem, fr] : frames) all_frames.push_back(std::move(fr));
  }
}

// Sampled crops (`sample.count` > 0): for every 360° frame of every query_360 sequence with an
// image and a pose, `count` rotations per camera (host/views/query_sampling.h), written under
// sample.out in the 360Loc layout with their poses and camera files.
void PlanSampledCrops(const Loc360Scene& scene, const CropOptions& options, CropSummary& summary,
                      std::vector<Frame>& all_frames, std::vector<PlanFailure>& unowned,
                      std::map<std::string, Camera>& cameras) {
  const CropSampling& sm = options.sample;
  // The cameras: the scene's camera_config/ first, then the presets.
  std::vector<std::string> names = options.cameras;
  if (names.empty())
    for (const auto& [name, cam] : scene.cameras) names.push_back(name);
  if (names.empty())
    throw std::invalid_argument("--sample: no camera_config/*.yaml in " + scene.root.string() + "; name the cameras with --cameras");
  // A camera file that is there but bad fails that camera's crops (named with the reason); the
  // other cameras' crops go on. A name that is neither a file nor a preset stops the run.
  std::map<std::string, Loc360Scene::CameraFileError> bad_cameras;
  for (const std::string& n : names) {
    if (auto bad = scene.camera_errors.find(n); bad != scene.camera_errors.end()) bad_cameras.emplace(n, bad->second);
    else cameras.emplace(n, scene.CameraOrPreset(n));
  }

  struct Out {
    size_t seq;
    std::string camera;
    fs::path dir;
    PoseList poses;
  };
  // The 360° sequences: the scene's query_360/, or one plain folder of images and a pose file.
  struct Source {
    std::string name;
    TimeOfDay time = TimeOfDay::Day;
    int index = 0;
    fs::path image_dir;
    std::vector<std::string> images;
    std::optional<fs::path> pose_file;
    std::optional<PoseFormat> format;  // nullopt: 360Loc json, read entry by entry
  };
  std::vector<Source> sources;
  if (sm.plain) {
    const auto parsed = ParseLoc360SequenceName(sm.plain->sequence);
    if (!parsed || parsed->camera != "360")
      throw std::invalid_argument("sequence name '" + sm.plain->sequence + "': expected <daytime|nighttime>_360_<k>");
    Source src{sm.plain->sequence, parsed->time, parsed->index, sm.plain->images, {}, sm.plain->poses, sm.plain->format};
    std::error_code ec;
    if (!fs::is_directory(sm.plain->images, ec)) throw std::invalid_argument("--images " + sm.plain->images.string() + ": not a folder");
    for (const auto& e : fs::directory_iterator(sm.plain->images))
      if (e.is_regular_file() && HasImageExtension(e.path()) && e.path().filename().string()[0] != '.')
        src.images.push_back(e.path().filename().string());
    std::sort(src.images.begin(), src.images.end());
    sources.push_back(std::move(src));
  } else {
    for (const Loc360Sequence* s360 : scene.Find(Loc360Kind::Query360))
      sources.push_back({s360->name, s360->time, s360->index, s360->image_dir, s360->images, s360->camera_pose_json, std::nullopt});
  }

  for (const Source& src : sources) {
    std::vector<Out> outs;
    const std::string time = src.time == TimeOfDay::Day ? "daytime" : "nighttime";
    for (const auto& [cname, cam] : cameras) {
      const std::string seq = time + "_" + cname + "_" + std::to_string(src.index);
      outs.push_back({summary.sequences.size(), cname, sm.out / ("query_" + cname) / seq, {}});
      summary.sequences.push_back({"query_" + cname, seq});
    }
    std::vector<size_t> all_seqs;
    for (const Out& o : outs) all_seqs.insert(all_seqs.end(), size_t(sm.count), o.seq);
    for (const auto& [cname, bad] : bad_cameras) {
      const size_t si = summary.sequences.size();
      summary.sequences.push_back({"query_" + cname, time + "_" + cname + "_" + std::to_string(src.index)});
      unowned.push_back({bad.file, bad.reason, std::vector<size_t>(src.images.size() * size_t(sm.count), si)});
    }

    std::map<std::string, Frame> frames;
    for (const std::string& f : src.images) {
      Frame& fr = frames[StemOf(f)];
      if (!fr.image) fr.image = src.image_dir / f;
    }
    if (!src.pose_file) {
      unowned.push_back({src.image_dir.parent_path() / "camera_pose.json", "no camera_pose.json (the 360° frames' poses)", all_seqs});
      continue;
    }
    const fs::path pose_file = *src.pose_file;
    try {
      if (src.format) {
        for (const NamedPose& p : ReadPoses(pose_file, *src.format)) frames[StemOf(p.name)].pose = p.pose;
      } else {
        PoseEntries e = ReadPoseEntries(pose_file);
        for (auto& [stem, pose] : e.good) frames[stem].pose = pose;
        for (auto& [stem, reason] : e.bad) frames[stem].pose_error = reason;
      }
    } catch (const std::exception& ex) {
      std::string reason = ex.what();
      if (reason.rfind(pose_file.string() + ": ", 0) == 0) reason = reason.substr(pose_file.string().size() + 2);
      unowned.push_back({pose_file, reason, all_seqs});
      continue;
    }
    for (auto& [stem, fr] : frames) {
      if (!fr.image) {
        fr.failures.push_back({src.image_dir / (stem + ".jpg"), "missing 360° frame image (its pose is in " + pose_file.filename().string() + ")", all_seqs});
      } else if (!fr.pose) {
        fr.failures.push_back({pose_file,
                               "frame " + stem + ": " + (fr.pose_error.empty() ? "no pose" : "malformed pose: " + fr.pose_error),
                               all_seqs});
      } else {
        const Mat3 frame_from_world = fr.pose->rotation.toRotationMatrix();
        const Eigen::Vector3d centre = fr.pose->center_in_world();
        for (Out& o : outs)
          for (int j = 0; j < sm.count; ++j) {
            const Mat3 frame_from_crop =
                SampleRotation(sm.seed, sm.fixed_rig ? o.camera : o.camera + "/" + src.name + "/" + stem, uint64_t(j),
                               sm.distribution);
            const std::string name = stem + "_" + std::to_string(j);
            fr.crops.push_back({o.seq, &cameras.at(o.camera), frame_from_crop, o.dir / "image" / (name + "." + options.extension)});
            // crop_from_world = crop_from_frame * frame_from_world; the crop shares the frame's centre.
            const Mat3 crop_from_world = frame_from_crop.transpose() * frame_from_world;
            Pose p;
            p.rotation = Eigen::Quaterniond(crop_from_world).normalized();
            p.translation = -(crop_from_world * centre);
            o.poses.push_back({name + "." + options.extension, p});
          }
      }
      all_frames.push_back(std::move(fr));
    }
    // The poses and cameras of every crop planned, whichever shard renders it (the same bytes
    // from every shard: each writes them whole, atomically, after removing the temps of a killed
    // writer of them).
    for (const Out& o : outs) {
      summary.stale_temps_removed += RemoveStaleTempsIn(o.dir);
      try {
        WritePoses(o.dir / "camera_pose.json", o.poses, PoseFormat::Loc360Json);
        WritePoses(o.dir / "camera_pose_hloc.txt", o.poses, PoseFormat::Hloc);
      } catch (const std::exception& ex) {
        unowned.push_back({o.dir / "camera_pose.json", std::string("cannot write the crop poses: ") + ex.what(), {}});
      }
    }
  }
  summary.stale_temps_removed += RemoveStaleTempsIn(sm.out / "camera_config");
  for (const auto& [cname, cam] : cameras) {
    const fs::path f = sm.out / "camera_config" / (cname + ".yaml");
    try {
      fs::create_directories(f.parent_path());
      WriteCameraFile(f, cam);
    } catch (const std::exception& ex) {
      std::string reason = ex.what();
      if (reason.rfind(f.string() + ": ", 0) == 0) reason = reason.substr(f.string().size() + 2);
      unowned.push_back({f, "cannot write the camera file: " + reason, {}});
    }
  }
}

}  // namespace

CropSummary RenderQueryCrops(const Loc360Scene& scene, const CropOptions& options, gpu::Context& context) {
  CheckOptions(options);
  CropSummary summary;
  std::vector<Frame> all_frames;
  std::vector<PlanFailure> unowned;  // failures that belong to no frame: shard 0 reports them
  std::map<std::string, Camera> sample_cameras;
  if (options.sample.count > 0)
    PlanSampledCrops(scene, options, summary, all_frames, unowned, sample_cameras);
  else
    PlanShippedCrops(scene, options, summary, all_frames, unowned);

  auto fail = [&](const fs::path& file, const std::string& reason, const std::vector<size_t>& seq_of_crops) {
    CropFailure f{file, reason, seq_of_crops.size()};
    for (size_t i : seq_of_crops) summary.sequences[i].failed++;
    summary.failures.push_back(f);
    if (options.on_failure) options.on_failure(summary.failures.back());
  };

  // This shard's frames: report their planning failures, skip what exists, stream the rest.
  if (options.shard.index == 0)
    for (const PlanFailure& f : unowned) fail(f.file, f.reason, f.seqs);
  std::vector<FrameTask> tasks;
  std::vector<fs::path> outputs;
  for (size_t i = 0; i < all_frames.size(); ++i) {
    if (!options.shard.Contains(i)) continue;
    Frame& fr = all_frames[i];
    for (const PlanFailure& f : fr.failures) fail(f.file, f.reason, f.seqs);
    if (fr.crops.empty()) continue;
    FrameTask task{*fr.image, std::nullopt, {}};
    // Crops go into the scene (or --sample's --out): a symlinked folder on the way may not lead
    // out of it (host/jobs/job.h, CheckInsideFolder), as for every job's outputs.
    const fs::path out_root = options.sample.count > 0 ? options.sample.out : scene.root;
    for (const PlannedCrop& c : fr.crops) {
      try {
        CheckInsideFolder(out_root, c.out);
      } catch (const std::exception& e) {
        fail(c.out, e.what(), {c.seq});
        continue;
      }
      outputs.push_back(c.out);
      if (OutputDone(c.out, options.force)) {
        summary.sequences[c.seq].skipped++;
        continue;
      }
      task.views.push_back({{*c.camera, c.frame_from_crop, options.interp}, c.out, std::nullopt, c.seq});
    }
    if (!task.views.empty()) tasks.push_back(std::move(task));
  }
  summary.stale_temps_removed += RemoveStaleTemps(outputs);

  StreamOptions stream = options.stream;
  stream.write = WriteOptions{options.jpeg_quality};
  stream.on_failure = [&](const StreamFailure& f) { fail(f.file, f.reason, f.tags); };
  stream.on_written = [&](const ViewTask& v) { summary.sequences[v.tag].written++; };
  stream.on_progress = options.on_progress;
  const StreamStats stats = RunFramePipeline(tasks, stream, context);
  summary.frames = tasks.size();
  summary.frames_read = stats.frames - stats.frames_failed;
  summary.submissions = stats.submissions;
  summary.peak_reserved_bytes = stats.peak_reserved_bytes;
  summary.seconds = stats.seconds;
  for (const CropSequenceCounts& c : summary.sequences) {
    if (options.on_sequence) options.on_sequence(c);
    summary.written += c.written;
    summary.skipped += c.skipped;
    summary.failed += c.failed;
  }
  return summary;
}

void FillJobSummary(const CropSummary& s, JobSummary& out) {
  out.unit = "crops";
  out.items = s.written + s.skipped + s.failed;
  out.written = s.written;
  out.skipped = s.skipped;
  out.failed = s.failed;
  out.stale_temps_removed = s.stale_temps_removed;
  out.seconds = s.seconds;
  out.failures.clear();
  for (const CropFailure& f : s.failures) out.failures.push_back({f.file, f.reason, f.crops});
  Json d;
  d["frames"] = {{"to_render", s.frames}, {"read", s.frames_read}};
  d["frames_per_second"] = s.seconds > 0 ? double(s.frames_read) / s.seconds : 0.0;
  d["submissions"] = s.submissions;
  d["peak_memory_bytes"] = s.peak_reserved_bytes;
  d["sequences"] = Json::array();
  for (const CropSequenceCounts& c : s.sequences)
    d["sequences"].push_back(
        {{"group", c.group}, {"name", c.name}, {"written", c.written}, {"skipped", c.skipped}, {"failed", c.failed}});
  out.details = d.dump();
}

std::string CropSummaryJson(const CropSummary& s, const std::string& scene, const Shard& shard, const std::string& device) {
  Json j;
  j["command"] = "crop";
  j["scene"] = scene;
  j["shard"] = shard.ToString();
  j["device"] = device;
  j["ok"] = s.ok();
  j["frames"] = {{"to_render", s.frames}, {"read", s.frames_read}};
  j["crops"] = {{"written", s.written}, {"skipped", s.skipped}, {"failed", s.failed}};
  j["seconds"] = s.seconds;
  j["frames_per_second"] = s.seconds > 0 ? double(s.frames_read) / s.seconds : 0.0;
  j["submissions"] = s.submissions;
  j["peak_memory_bytes"] = s.peak_reserved_bytes;
  j["stale_temps_removed"] = s.stale_temps_removed;
  j["sequences"] = Json::array();
  for (const CropSequenceCounts& c : s.sequences)
    j["sequences"].push_back(
        {{"group", c.group}, {"name", c.name}, {"written", c.written}, {"skipped", c.skipped}, {"failed", c.failed}});
  j["failures"] = Json::array();
  for (const CropFailure& f : s.failures)
    j["failures"].push_back({{"file", f.file.string()}, {"reason", f.reason}, {"crops", f.crops}});
  return j.dump(2);
}

}  // namespace vircam
