#include "host/dataset/loc360.h"
#include "host/io/image_io.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>
#include <system_error>

#include "engine/core/camera_file.h"
#include "engine/core/names.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const fs::path& path, const std::string& reason) {
  throw std::runtime_error(path.string() + ": " + reason);
}

bool Hidden(const fs::path& p) { return p.filename().string().starts_with('.'); }

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// The non-hidden entries of `dir`, sorted by name; `want_dirs` picks directories or regular files.
std::vector<fs::path> Entries(const fs::path& dir, bool want_dirs) {
  std::vector<fs::path> out;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) Fail(dir, "cannot list: " + ec.message());
  for (const fs::directory_entry& e : it) {
    if (Hidden(e.path())) continue;
    std::error_code tec;
    const bool match = want_dirs ? e.is_directory(tec) : e.is_regular_file(tec);
    if (match) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool AllDigits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}
bool AllAlnum(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)); });
}

Loc360Sequence OpenSequence(const fs::path& dir, Loc360Kind kind, const std::string& group,
                            const std::string& camera) {
  Loc360Sequence s;
  s.kind = kind;
  s.group = group;
  s.name = dir.filename().string();
  s.dir = dir;
  const std::optional<Loc360SequenceName> parsed = ParseLoc360SequenceName(s.name);
  if (!parsed)
    Fail(dir, "sequence name is not <daytime|nighttime>_<camera>_<k> (e.g. daytime_360_0)");
  if (parsed->camera != camera)
    Fail(dir, "sequence of camera \"" + parsed->camera + "\" in " + group + "/, which holds camera \"" +
                  camera + "\"");
  s.camera = parsed->camera;
  s.time = parsed->time;
  s.index = parsed->index;

  s.image_dir = dir / "image";
  if (IsDir(s.image_dir))
    for (const fs::path& f : Entries(s.image_dir, /*want_dirs=*/false))
      if (HasImageExtension(f)) s.images.push_back(f.filename().string());

  const fs::path json = dir / "camera_pose.json";
  std::error_code ec;
  if (fs::is_regular_file(json, ec)) s.camera_pose_json = json;
  else if (!s.images.empty())
    Fail(dir, "has " + std::to_string(s.images.size()) + " images in image/ but no camera_pose.json");
  return s;
}

}  // namespace

std::string_view TimeOfDayName(TimeOfDay t) { return t == TimeOfDay::Day ? "day" : "night"; }

namespace {
constexpr Loc360Kind kLoc360Kinds[] = {Loc360Kind::Mapping, Loc360Kind::Query360, Loc360Kind::QueryCamera};
}  // namespace

std::string_view Loc360KindName(Loc360Kind kind) {
  switch (kind) {
    case Loc360Kind::Mapping: return "mapping";
    case Loc360Kind::Query360: return "query_360";
    case Loc360Kind::QueryCamera: return "query_camera";
  }
  return "?";
}

std::vector<std::string_view> Loc360KindNames() {
  std::vector<std::string_view> names;
  for (Loc360Kind k : kLoc360Kinds) names.push_back(Loc360KindName(k));
  return names;
}

Loc360Kind Loc360KindFromName(std::string_view name) {
  for (Loc360Kind k : kLoc360Kinds)
    if (name == Loc360KindName(k)) return k;
  throw std::invalid_argument("kind '" + std::string(name) + "': use " + ChoiceList(Loc360KindNames()));
}

std::optional<Loc360SequenceName> ParseLoc360SequenceName(std::string_view name) {
  const size_t a = name.find('_');
  const size_t b = name.rfind('_');
  if (a == std::string_view::npos || a == b) return std::nullopt;
  const std::string_view time = name.substr(0, a), camera = name.substr(a + 1, b - a - 1),
                         index = name.substr(b + 1);
  Loc360SequenceName out;
  if (time == "daytime") out.time = TimeOfDay::Day;
  else if (time == "nighttime") out.time = TimeOfDay::Night;
  else return std::nullopt;
  if (!AllAlnum(camera) || !AllDigits(index) || index.size() > 9) return std::nullopt;
  out.camera = std::string(camera);
  out.index = std::stoi(std::string(index));
  return out;
}

std::vector<const Loc360Sequence*> Loc360Scene::Find(Loc360Kind kind, std::string_view camera) const {
  std::vector<const Loc360Sequence*> out;
  for (const Loc360Sequence& s : sequences)
    if (s.kind == kind && (camera.empty() || s.camera == camera)) out.push_back(&s);
  return out;
}

Loc360Scene OpenLoc360Scene(const std::filesystem::path& root) {
  if (!IsDir(root)) Fail(root, "not a directory (expected a 360Loc scene folder)");
  Loc360Scene scene;
  scene.root = root;

  if (const fs::path cfg = root / "camera_config"; IsDir(cfg))
    for (const fs::path& f : Entries(cfg, /*want_dirs=*/false))
      if (const std::string ext = Lower(f.extension().string()); ext == ".yaml" || ext == ".yml") {
        try {
          scene.cameras.emplace(f.stem().string(), ReadCameraFile(f));
        } catch (const std::exception& e) {
          std::string reason = e.what();  // its errors name the file
          if (reason.rfind(f.string() + ": ", 0) == 0) reason = reason.substr(f.string().size() + 2);
          scene.camera_errors.emplace(f.stem().string(), Loc360Scene::CameraFileError{f, reason});
        }
      }

  if (const fs::path pose = root / "pose"; IsDir(pose))
    for (const fs::path& f : Entries(pose, /*want_dirs=*/false))
      if (Lower(f.extension().string()) == ".txt") scene.pose_files.push_back(f);

  // Entries() is sorted, so mapping < query_360 < query_<camera>, and names within each.
  for (const fs::path& group_dir : Entries(root, /*want_dirs=*/true)) {
    const std::string group = group_dir.filename().string();
    Loc360Kind kind;
    std::string camera;
    if (group == "mapping") kind = Loc360Kind::Mapping, camera = "360";
    else if (group == "query_360") kind = Loc360Kind::Query360, camera = "360";
    else if (group.starts_with("query_")) {
      kind = Loc360Kind::QueryCamera;
      camera = group.substr(6);
      if (!AllAlnum(camera)) Fail(group_dir, "query folder is not query_<camera> (camera: letters and digits)");
    } else {
      continue;  // camera_config/, pose/ and anything else that is not a sequence group
    }
    for (const fs::path& seq_dir : Entries(group_dir, /*want_dirs=*/true))
      scene.sequences.push_back(OpenSequence(seq_dir, kind, group, camera));
  }
  return scene;
}

Camera Loc360Scene::CameraOrPreset(const std::string& name) const {
  if (auto it = cameras.find(name); it != cameras.end()) return it->second;
  if (auto bad = camera_errors.find(name); bad != camera_errors.end()) throw std::runtime_error(bad->second.message());
  if (auto preset = CameraPreset(name)) return *preset;
  throw std::invalid_argument("camera '" + name + "' is neither a camera_config/ file of " + root.string() + " nor a preset");
}

std::string Loc360Scene::MissingCameraReason(const std::string& name) const {
  if (auto bad = camera_errors.find(name); bad != camera_errors.end()) return bad->second.message();
  return (root / "camera_config" / (name + ".yaml")).string() + ": no such camera file";
}

}  // namespace vircam
