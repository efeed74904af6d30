// vircam crop: 360Loc's crop queries rendered from their 360° frames (host/crop.h).
#include "host/crop.h"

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
#include "host/dataset/pose.h"
#include "host/image_io.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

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

struct Job {
  size_t seq;  // index into summary.sequences
  const Camera* camera;
  Mat3 frame_from_crop;
  fs::path out;
};

struct Frame {
  std::optional<fs::path> image;
  std::optional<Pose> pose;
  std::string pose_error;  // why its pose entry was rejected, if it was
  std::vector<Job> jobs;
};

void CheckOptions(const CropOptions& o) {
  WriteOptions{o.jpeg_quality}.Check();
  const std::string ext = Lower(o.extension);
  const char* ok[] = {"jpg", "jpeg", "png", "tif", "tiff"};
  if (std::find(std::begin(ok), std::end(ok), ext) == std::end(ok))
    throw std::invalid_argument("output extension '" + o.extension + "': expected jpg, jpeg, png, tif or tiff");
}

}  // namespace

CropSummary RenderQueryCrops(const Loc360Scene& scene, const CropOptions& options, gpu::Context& context) {
  CheckOptions(options);
  const bool jpeg_out = Lower(options.extension) == "jpg" || Lower(options.extension) == "jpeg";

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

  CropSummary summary;
  for (const Loc360Sequence* s : seqs) summary.sequences.push_back({s->group, s->name});

  auto fail = [&](const fs::path& file, const std::string& reason, std::vector<size_t> seq_of_crops) {
    CropFailure f{file, reason, seq_of_crops.size()};
    for (size_t i : seq_of_crops) summary.sequences[i].failed++;
    summary.failures.push_back(f);
    if (options.on_failure) options.on_failure(summary.failures.back());
  };

  // Crop sequences grouped by their query_360 sequence, so that one decode feeds all cameras.
  std::map<std::string, std::vector<size_t>> by_360;
  for (size_t i = 0; i < seqs.size(); ++i) by_360[Seq360Name(*seqs[i])].push_back(i);

  Remapper remapper(context);
  const WriteOptions write_options{options.jpeg_quality};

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

    // Plan every crop of every member sequence onto its frame.
    for (size_t si : members) {
      const Loc360Sequence& s = *seqs[si];
      CropSequenceCounts& counts = summary.sequences[si];
      if (!s.camera_pose_json) continue;  // nothing to render
      PoseEntries crops;
      try {
        crops = ReadPoseEntries(*s.camera_pose_json);
      } catch (const std::exception& ex) {
        fail(*s.camera_pose_json, ex.what(), {si});
        continue;
      }
      for (auto& [stem, reason] : crops.bad) fail(*s.camera_pose_json, reason, {si});
      const size_t n = crops.good.size();
      auto cam = scene.cameras.find(s.camera);
      if (cam == scene.cameras.end()) {
        fail(scene.root / "camera_config" / (s.camera + ".yaml"), "no such camera file (needed by " + s.group + "/" + s.name + ")",
             std::vector<size_t>(n, si));
        continue;
      }
      if (frames_error) {
        fail(frames_error_file, *frames_error, std::vector<size_t>(n, si));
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
          fail(*s.camera_pose_json, "crop " + stem + ": no 360° frame in query_360/" + name360 + " whose name it starts with", {si});
          continue;
        }
        const std::string fstem = stem.substr(0, best);
        if (!frame->image) {
          fail(dir360 / "image" / (fstem + ".jpg"), "missing 360° frame image (needed by " + crop_where + ")", {si});
          continue;
        }
        if (!frame->pose) {
          fail(*seq360->camera_pose_json,
               "frame " + fstem + ": " + (frame->pose_error.empty() ? "no pose" : "malformed pose: " + frame->pose_error) +
                   " (needed by " + crop_where + ")",
               {si});
          continue;
        }
        const fs::path out = s.dir / "image" / (stem + "." + options.extension);
        std::error_code ec;
        if (!options.force && fs::exists(out, ec)) {
          counts.skipped++;
          continue;
        }
        // frame_from_crop = R_wc(frame)^T R_wc(crop) = R_cw(frame) R_wc(crop).
        const Mat3 frame_from_crop = frame->pose->rotation.toRotationMatrix() * crop_pose.rotation.toRotationMatrix().transpose();
        frame->jobs.push_back({si, &cam->second, frame_from_crop, out});
      }
    }

    // Render: one decode, one upload and one submission per frame.
    for (auto& [fstem, frame] : frames) {
      if (frame.jobs.empty()) continue;
      std::vector<size_t> all;
      for (const Job& j : frame.jobs) all.push_back(j.seq);
      std::vector<RemapResult> results;
      try {
        const ImageInfo info = ProbeImage(*frame.image);
        remapper.RequireInputFits(info.width, info.height, info.channels, info.type);
        Image img = ReadImage(*frame.image);
        summary.frames_read++;
        if (jpeg_out) {
          if (img.type != PixelType::U8) img = ConvertPixelType(img, PixelType::U8);
          if (img.channels == 2) img = ConvertChannels(img, 1);
          if (img.channels == 4) img = ConvertChannels(img, 3);
        }
        const Camera frame_cam = Camera::Equirect(img.width, img.height);
        Remapper::ResidentImage resident = remapper.Upload(img);
        Remapper::Input input{nullptr, frame_cam, &resident};
        std::vector<Remapper::Job> jobs;
        for (const Job& j : frame.jobs) jobs.push_back({0, {*j.camera, j.frame_from_crop, options.interp}, false});
        results = remapper.Run(std::span(&input, 1), jobs);
      } catch (const std::exception& ex) {
        std::string reason = ex.what();
        const std::string prefix = frame.image->string() + ": ";
        if (reason.rfind(prefix, 0) == 0) reason = reason.substr(prefix.size());  // the file is named once
        fail(*frame.image, reason, all);
        continue;
      }
      for (size_t k = 0; k < frame.jobs.size(); ++k) {
        const Job& j = frame.jobs[k];
        try {
          fs::create_directories(j.out.parent_path());
          WriteImage(j.out, results[k].image, write_options);
          summary.sequences[j.seq].written++;
        } catch (const std::exception& ex) {
          fail(j.out, ex.what(), {j.seq});
        }
      }
    }
    for (size_t si : members)
      if (options.on_sequence) options.on_sequence(summary.sequences[si]);
  }

  for (const CropSequenceCounts& c : summary.sequences) {
    summary.written += c.written;
    summary.skipped += c.skipped;
    summary.failed += c.failed;
  }
  return summary;
}

}  // namespace vircam
