// VC1 and VC2 image sets (host/views/virtual_views.h).
#include "host/views/virtual_views.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>
#include <span>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/core/camera_file.h"
#include "engine/core/rotation.h"
#include "host/io/atomic_file.h"
#include "host/io/image_io.h"
#include "host/jobs/job.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

void CheckCommon(const ViewJobOptions& o) {
  if (o.out.empty()) throw std::invalid_argument("--out is required");
  WriteOptions{o.jpeg_quality}.Check();
  o.stream.Check();
  std::string e = o.extension;
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  const char* ok[] = {"jpg", "jpeg", "png", "tif", "tiff"};
  if (std::find(std::begin(ok), std::end(ok), e) == std::end(ok))
    throw std::invalid_argument("output extension '" + o.extension + "': expected jpg, jpeg, png, tif or tiff");
}

std::string Stem(const std::string& name) { return fs::path(name).stem().string(); }

void WriteText(const fs::path& p, const std::string& text) {
  WriteFileAtomic(p, std::as_bytes(std::span(text.data(), text.size())));
}

// The shard's frames, minus the views already written; then the pipeline.
// `shared`: the folders of the small files every shard writes whole (their stale temps go too).
ViewJobSummary Stream(std::vector<FrameTask> all, std::vector<StreamFailure> unowned, const std::vector<fs::path>& shared,
                      const ViewJobOptions& o, gpu::Context& ctx) {
  ViewJobSummary sum;
  for (const fs::path& dir : shared) sum.stale_temps_removed += RemoveStaleTempsIn(dir);
  auto fail = [&](const StreamFailure& f) {
    sum.failed += f.tags.size();
    sum.failures.push_back(f);
    if (o.on_failure) o.on_failure(f);
  };
  if (o.shard.index == 0)
    for (const StreamFailure& f : unowned) fail(f);
  std::vector<FrameTask> tasks;
  std::vector<fs::path> outputs;
  for (size_t i = 0; i < all.size(); ++i) {
    if (!o.shard.Contains(i)) continue;
    FrameTask t{all[i].input, all[i].input_camera, {}};
    for (ViewTask& v : all[i].views) {
      // A symlinked folder on the way may not lead out of --out (host/jobs/job.h, CheckInsideFolder).
      try {
        CheckInsideFolder(o.out, v.image);
        if (v.mask) CheckInsideFolder(o.out, *v.mask);
      } catch (const std::exception& e) {
        fail({v.image, e.what(), {v.tag}});
        continue;
      }
      outputs.push_back(v.image);
      if (v.mask) outputs.push_back(*v.mask);
      if (OutputDone(v.image, o.force)) {
        sum.skipped++;
        continue;
      }
      t.views.push_back(std::move(v));
    }
    if (!t.views.empty()) tasks.push_back(std::move(t));
  }
  sum.stale_temps_removed += RemoveStaleTemps(outputs);
  StreamOptions s = o.stream;
  s.write = WriteOptions{o.jpeg_quality};
  s.on_failure = fail;
  s.on_written = [&](const ViewTask&) { sum.written++; };
  s.on_progress = o.on_progress;
  const StreamStats st = RunFramePipeline(tasks, s, ctx);
  sum.inputs = tasks.size();
  sum.inputs_read = st.frames - st.frames_failed;
  sum.submissions = st.submissions;
  sum.peak_reserved_bytes = st.peak_reserved_bytes;
  sum.seconds = st.seconds;
  return sum;
}

Json MatrixJson(const Mat3& r) {
  Json m = Json::array();
  for (int i = 0; i < 3; ++i) m.push_back({r(i, 0), r(i, 1), r(i, 2)});
  return m;
}

}  // namespace

void ViewJobSummary::Fill(JobSummary& out) const {
  out.unit = "views";
  out.items = written + skipped + failed;
  out.written = written;
  out.skipped = skipped;
  out.failed = failed;
  out.stale_temps_removed = stale_temps_removed;
  out.seconds = seconds;
  out.failures.clear();
  for (const StreamFailure& f : failures) out.failures.push_back({f.file, f.reason, f.tags.size()});
  nlohmann::ordered_json d;
  d["inputs"] = {{"to_render", inputs}, {"read", inputs_read}};
  d["inputs_per_second"] = seconds > 0 ? double(inputs_read) / seconds : 0.0;
  d["submissions"] = submissions;
  d["peak_memory_bytes"] = peak_reserved_bytes;
  out.details = d.dump();
}

std::vector<CubeFace> CubeFaces(int count) {
  if (count != 5 && count != 6) throw std::invalid_argument("cube faces: 6, or 5 without the bottom face");
  std::vector<CubeFace> f = {{"front", RotationFromYawPitchRoll(0, 0, 0)},  {"right", RotationFromYawPitchRoll(90, 0, 0)},
                             {"back", RotationFromYawPitchRoll(180, 0, 0)}, {"left", RotationFromYawPitchRoll(-90, 0, 0)},
                             {"up", RotationFromYawPitchRoll(0, 90, 0)},    {"down", RotationFromYawPitchRoll(0, -90, 0)}};
  f.resize(size_t(count));
  return f;
}

Camera CubeFaceCamera(int size) {
  if (size < 1) throw std::invalid_argument("cube face size must be >= 1");
  const double h = size / 2.0;
  return Camera(size, size, PinholeModel{h, h, h, h});
}

ViewJobSummary RenderVc1(const Loc360Scene& scene, const Vc1Options& vc1, const ViewJobOptions& o, gpu::Context& ctx) {
  CheckCommon(o);
  std::set<std::string> found;
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) found.insert(s->camera);
  for (const std::string& c : o.cameras)
    if (!found.count(c)) throw std::invalid_argument("--cameras: no query_" + c + "/ sequence in " + scene.root.string());
  std::vector<FrameTask> all;
  std::vector<StreamFailure> unowned;
  std::vector<fs::path> shared;
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) {
    if (!o.cameras.empty() && std::find(o.cameras.begin(), o.cameras.end(), s->camera) == o.cameras.end()) continue;
    const fs::path dir = o.out / s->group / s->name;
    auto cam = scene.cameras.find(s->camera);
    if (cam == scene.cameras.end()) {
      if (auto bad = scene.camera_errors.find(s->camera); bad != scene.camera_errors.end())
        unowned.push_back({bad->second.file, bad->second.reason, std::vector<size_t>(s->images.size(), 0)});
      else
        unowned.push_back({scene.root / "camera_config" / (s->camera + ".yaml"),
                           "no such camera file (needed by " + s->group + "/" + s->name + ")",
                           std::vector<size_t>(s->images.size(), 0)});
      continue;
    }
    if (s->camera_pose_json) {
      shared.push_back(dir);
      try {
        CheckInsideFolder(o.out, dir / "camera_pose.json");
        std::ifstream in(*s->camera_pose_json, std::ios::binary);
        std::stringstream text;
        text << in.rdbuf();
        WriteText(dir / "camera_pose.json", text.str());
      } catch (const std::exception& e) {
        unowned.push_back({dir / "camera_pose.json", e.what(), {}});
      }
    }
    for (const std::string& name : s->images) {
      FrameTask t{s->image_dir / name, cam->second, {}};
      t.views.push_back({{vc1.sphere, Mat3::Identity(), o.interp},
                         dir / "image" / (Stem(name) + "." + o.extension),
                         dir / "mask" / (Stem(name) + ".png"),
                         0});
      all.push_back(std::move(t));
    }
  }
  return Stream(std::move(all), std::move(unowned), shared, o, ctx);
}

ViewJobSummary RenderVc2(const Loc360Scene& scene, const Vc2Options& vc2, const ViewJobOptions& o, gpu::Context& ctx) {
  CheckCommon(o);
  if (vc2.yaws < 1) throw std::invalid_argument("--yaws must be >= 1");
  const std::vector<CubeFace> faces = CubeFaces(vc2.cube_faces);
  std::vector<std::pair<std::string, Camera>> cameras = {{"cube_face", CubeFaceCamera(vc2.cube_size)}};
  // A camera file the scene could not read fails that camera's views only (named once below);
  // a name that is neither a file nor a preset is a usage error (CameraOrPreset throws).
  std::vector<const Loc360Scene::CameraFileError*> bad_cameras;
  for (const std::string& c : o.cameras) {
    if (auto bad = scene.camera_errors.find(c); bad != scene.camera_errors.end()) {
      bad_cameras.push_back(&bad->second);
      continue;
    }
    cameras.emplace_back(c, scene.CameraOrPreset(c));
  }
  // The views of one reference: (name, camera index, reference_from_view).
  struct View {
    std::string name;
    size_t camera;
    Mat3 reference_from_view;
  };
  std::vector<View> views;
  for (const CubeFace& f : faces) views.push_back({"cube_" + f.name, 0, f.reference_from_face});
  for (size_t c = 1; c < cameras.size(); ++c)
    for (int k = 0; k < vc2.yaws; ++k) {
      const double yaw = 360.0 * k / vc2.yaws;
      char name[64];
      std::snprintf(name, sizeof name, "%s_yaw%03d", cameras[c].first.c_str(), int(std::lround(yaw)));
      views.push_back({name, c, RotationFromYawPitchRoll(yaw > 180 ? yaw - 360 : yaw, 0, 0)});
    }

  std::vector<FrameTask> all;
  std::vector<StreamFailure> unowned;
  size_t references = 0;
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::Mapping)) references += s->images.size();
  for (const Loc360Scene::CameraFileError* bad : bad_cameras)
    unowned.push_back({bad->file, bad->reason, std::vector<size_t>(references * size_t(vc2.yaws), 0)});
  Json index = Json::array();
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::Mapping))
    for (const std::string& image : s->images) {
      FrameTask t{s->image_dir / image, std::nullopt, {}};
      const fs::path rel = fs::path(s->group) / s->name / Stem(image);
      for (const View& v : views) {
        const fs::path file = rel / (v.name + "." + o.extension);
        t.views.push_back({{cameras[v.camera].second, v.reference_from_view, o.interp}, o.out / file, std::nullopt, 0});
        index.push_back({{"view", file.string()},
                         {"reference", (fs::path(s->group) / s->name / "image" / image).string()},
                         {"camera", cameras[v.camera].first},
                         {"reference_from_view", MatrixJson(v.reference_from_view)}});
      }
      all.push_back(std::move(t));
    }
  // The index and the cameras, whole, from every shard (the same bytes).
  try {
    Json doc;
    doc["cube_faces"] = vc2.cube_faces;
    doc["views"] = std::move(index);
    WriteText(o.out / "vc2_index.json", doc.dump(1) + "\n");
    for (const auto& [name, cam] : cameras) {
      fs::create_directories(o.out / "camera_config");
      CheckInsideFolder(o.out, o.out / "camera_config" / (name + ".yaml"));
      WriteCameraFile(o.out / "camera_config" / (name + ".yaml"), cam);
    }
  } catch (const std::exception& e) {
    unowned.push_back({o.out / "vc2_index.json", std::string("cannot write the index or the camera files: ") + e.what(), {}});
  }
  return Stream(std::move(all), std::move(unowned), {o.out, o.out / "camera_config"}, o, ctx);
}

}  // namespace vircam
