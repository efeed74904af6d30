#include "engine/core/camera_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

namespace vircam {
namespace {

[[noreturn]] void Fail(std::string_view origin, const std::string& reason) {
  throw std::runtime_error(std::string(origin) + ": " + reason);
}

std::string KnownModels() {
  std::string s;
  for (std::string_view n : CameraModelNames()) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

// Parses a whole string as a double (correctly rounded, so shortest-form output reads back
// exactly). Accepts a leading '+', rejects trailing characters.
std::optional<double> ParseDouble(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

// The shortest text that reads back to the same double, made a YAML 1.1 float where it has an
// exponent ("1e-05" -> "1.0e-05"), so PyYAML (360Loc's reader) reads a number too.
std::string FormatDouble(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, ec == std::errc() ? end : buf);
  if (auto e = s.find('e'); e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

// ---- the file keys: imgw, imgh, the model's keys (its struct's kKeys, camera.h), fov ----

// The value source of a reader: a function returning a key's number, or nullopt if it is absent
// (it throws itself for a present but non-numeric value).
using GetNumber = std::function<std::optional<double>(const char* key)>;

// Builds the camera from the keys; `model` may be empty (then inferred as 360Loc's files need).
// `has` says whether a key is present (for the inference).
Camera CameraFromFileKeys(std::string_view origin, std::string model, const std::function<bool(const char*)>& has,
                          const GetNumber& get) {
  if (model.empty()) {
    if (has("xi") && has("alpha")) {
      model = kCameraModelName<DoubleSphereModel>;
    } else if (has("xi") || has("alpha")) {
      Fail(origin, std::string("has '") + (has("xi") ? "xi" : "alpha") + "' but not '" +
                       (has("xi") ? "alpha" : "xi") + "': say which camera it is with 'model:' (" +
                       KnownModels() + ")");
    } else {
      model = kCameraModelName<PinholeModel>;
    }
  }
  const std::optional<CameraModel> named = CameraModelNamed(model);
  if (!named) Fail(origin, "unknown camera model '" + model + "' (known: " + KnownModels() + ")");

  auto need = [&](std::string_view key) {
    if (auto v = get(std::string(key).c_str())) return *v;
    Fail(origin, "missing key '" + std::string(key) + "' (a " + model + " camera needs " + CameraModelNeeds(*named) + ")");
  };
  auto need_int = [&](const char* key) {
    double v = need(key);
    if (v != std::floor(v) || v < 1 || v > std::numeric_limits<int>::max())
      Fail(origin, std::string("'") + key + "' must be a positive whole number of pixels (" + key + "=" +
                       FormatDouble(v) + ")");
    return int(v);
  };
  int w = need_int("imgw");
  int h = need_int("imgh");
  CameraModel m = CameraModelFromKeys(model, w, h, need);
  try {
    return Camera(w, h, std::move(m), get("fov"));
  } catch (const std::invalid_argument& e) {
    Fail(origin, e.what());
  }
}

// The keys of a camera in file order: 360Loc's (imgw imgh fx fy cx cy xi alpha), then the others,
// then fov. Integers are the image size.
struct KeyValue {
  std::string_view key;
  double value;
  bool is_int = false;
};

std::vector<KeyValue> KeysOf(const Camera& c) {
  std::vector<KeyValue> kv = {{"imgw", double(c.width()), true}, {"imgh", double(c.height()), true}};
  for (const auto& [key, value] : CameraModelValues(c.model())) kv.push_back({key, value});
  if (auto fov = c.fov_limit_deg()) kv.push_back({"fov", *fov});
  return kv;
}

// ---- YAML ----

std::string YamlWhere(std::string_view origin, const YAML::Mark& mark) {
  std::string s(origin);
  if (!mark.is_null()) s += ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  return s;
}

// OpenCV's FileStorage writes "%YAML:1.0" as its first line, which is not YAML; it becomes an empty
// line, so yaml-cpp's line numbers stay those of the file.
std::string StripOpenCvDirective(std::string_view text) {
  std::string s(text);
  if (s.rfind("\xEF\xBB\xBF", 0) == 0) s.erase(0, 3);  // UTF-8 byte order mark
  if (s.rfind("%YAML:", 0) == 0) s.erase(0, std::min(s.find('\n'), s.size()));
  return s;
}

// ---- JSON ----

bool IsJson(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  if (ext == ".json") return true;
  if (ext == ".yaml" || ext == ".yml") return false;
  Fail(path.string(), "unknown camera file extension '" + ext + "' (use .yaml, .yml or .json)");
}

// ---- atomic write: temp file beside the destination, fsync, rename ----

void WriteAtomic(const std::filesystem::path& path, std::string_view bytes) {
  const std::string where = path.string();
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  std::random_device rd;
  char tag[32];
  std::snprintf(tag, sizeof tag, ".tmp.%d.%08x", int(::getpid()), unsigned(rd()));
  const std::filesystem::path temp = dir / ("." + path.filename().string() + tag + path.extension().string());

  int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) Fail(where, "cannot create a temp file in '" + dir.string() + "': " + std::strerror(errno));
  auto fail = [&](const char* what) {
    int err = errno;
    if (fd >= 0) ::close(fd);
    ::unlink(temp.c_str());
    Fail(where, std::string(what) + ": " + std::strerror(err));
  };
  for (size_t done = 0; done < bytes.size();) {
    ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("cannot write");
    done += size_t(n);
  }
  if (::fsync(fd) != 0) fail("cannot sync");
  int rc = ::close(fd);
  fd = -1;
  if (rc != 0) fail("cannot close");
  if (::rename(temp.c_str(), path.c_str()) != 0) fail("cannot replace the file");
}

}  // namespace

Camera CameraFromYaml(std::string_view text, std::string_view origin) {
  YAML::Node root;
  try {
    root = YAML::Load(StripOpenCvDirective(text));
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(YamlWhere(origin, e.mark) + ": YAML parse error: " + e.msg);
  }
  if (root.IsNull()) Fail(origin, "empty camera file");
  if (!root.IsMap()) Fail(YamlWhere(origin, root.Mark()), "expected a mapping of camera keys (imgw: ..., imgh: ...)");

  const YAML::Node& keys = root;  // const: looking a key up must not insert it
  auto has = [&](const char* key) { return bool(keys[key]); };
  GetNumber get = [&](const char* key) -> std::optional<double> {
    const YAML::Node n = keys[key];
    if (!n || (n.IsNull() && std::string_view(key) == "fov")) return std::nullopt;  // fov: ~ is no limit
    const std::string where = YamlWhere(origin, n.Mark());
    if (n.IsNull()) Fail(where, std::string("'") + key + "' has no value (it must be a number)");
    if (!n.IsScalar()) Fail(where, std::string("'") + key + "' must be a number");
    // A quoted scalar ("1280") is a string in YAML (and in 360Loc's PyYAML reader): not a number.
    std::optional<double> v = n.Tag() == "!" ? std::nullopt : ParseDouble(n.Scalar());
    if (!v) Fail(where, std::string("'") + key + "' must be a number, got '" + n.Scalar() + "'");
    return v;
  };
  std::string model;
  if (const YAML::Node m = keys["model"]) {
    if (!m.IsScalar()) Fail(YamlWhere(origin, m.Mark()), "'model' must be a name (" + KnownModels() + ")");
    model = m.Scalar();
    if (model.empty()) Fail(YamlWhere(origin, m.Mark()), "'model' is empty (" + KnownModels() + ")");
  }
  return CameraFromFileKeys(origin, model, has, get);
}

std::string CameraToYaml(const Camera& camera) {
  std::string s = "model: " + std::string(camera.model_name()) + "\n";
  for (const KeyValue& kv : KeysOf(camera))
    s += std::string(kv.key) + ": " + (kv.is_int ? std::to_string(int(kv.value)) : FormatDouble(kv.value)) + "\n";
  return s;
}

Camera CameraFromJson(std::string_view text, std::string_view origin) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    Fail(origin, std::string("JSON parse error: ") + e.what());
  }
  if (!root.is_object()) Fail(origin, "expected a JSON object of camera keys ({\"imgw\": ..., ...})");
  auto has = [&](const char* key) { return root.contains(key); };
  GetNumber get = [&](const char* key) -> std::optional<double> {
    auto it = root.find(key);
    if (it == root.end() || (it->is_null() && std::string_view(key) == "fov")) return std::nullopt;
    if (!it->is_number()) Fail(origin, std::string("'") + key + "' must be a number, got " + it->dump());
    return it->get<double>();
  };
  std::string model;
  if (auto it = root.find("model"); it != root.end()) {
    if (!it->is_string() || it->get<std::string>().empty())
      Fail(origin, "'model' must be a name (" + KnownModels() + "), got " + it->dump());
    model = it->get<std::string>();
  }
  return CameraFromFileKeys(origin, model, has, get);
}

std::string CameraToJson(const Camera& camera) {
  nlohmann::ordered_json j;
  j["model"] = std::string(camera.model_name());
  for (const KeyValue& kv : KeysOf(camera)) {
    if (kv.is_int) j[std::string(kv.key)] = int(kv.value);
    else j[std::string(kv.key)] = kv.value;  // nlohmann writes the shortest round-trip form
  }
  return j.dump(2) + "\n";
}

Camera ReadCameraFile(const std::filesystem::path& path) {
  const std::string where = path.string();
  const bool json = IsJson(path);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) Fail(where, "no such file");
  if (std::filesystem::is_directory(path, ec)) Fail(where, "is a directory, not a camera file");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(where, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) Fail(where, "cannot read");
  return json ? CameraFromJson(text.str(), where) : CameraFromYaml(text.str(), where);
}

void WriteCameraFile(const std::filesystem::path& path, const Camera& camera) {
  WriteAtomic(path, IsJson(path) ? CameraToJson(camera) : CameraToYaml(camera));
}

std::optional<Camera> CameraPreset(std::string_view name) {
  std::optional<std::string_view> text = CameraPresetText(name);
  if (!text) return std::nullopt;
  return CameraFromYaml(*text, "camera preset '" + std::string(name) + "' (assets/cameras/" + std::string(name) +
                                   ".yaml)");
}

Camera ResolveCamera(std::string_view spec, std::optional<std::pair<int, int>> default_equirect_size) {
  const std::string quoted = "camera '" + std::string(spec) + "'";
  if (std::optional<Camera> preset = CameraPreset(spec)) return *preset;

  auto equirect = [&](int w, int h) {
    try {
      return Camera::Equirect(w, h);
    } catch (const std::invalid_argument& e) {
      Fail(quoted, e.what());
    }
  };
  if (spec == "equirect") {
    if (!default_equirect_size) Fail(quoted, "equirect needs a size: use equirect:WxH");
    return equirect(default_equirect_size->first, default_equirect_size->second);
  }
  if (spec.rfind("equirect:", 0) == 0) {
    std::string_view size = spec.substr(9);
    size_t x = size.find_first_of("xX");
    int w = 0, h = 0;
    auto parse = [](std::string_view s, int& v) {
      auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      return !s.empty() && ec == std::errc() && end == s.data() + s.size();
    };
    if (x == std::string_view::npos || !parse(size.substr(0, x), w) || !parse(size.substr(x + 1), h))
      Fail(quoted, "bad equirect size '" + std::string(size) + "': use equirect:WxH, e.g. equirect:4096x2048");
    return equirect(w, h);
  }
  if (spec.rfind("cube:", 0) == 0) {
    // cube:S (horizon, 6S x S) or cube:S:dice (4S x 3S) or cube:S:horizon.
    std::string_view rest = spec.substr(5);
    const size_t colon = rest.find(':');
    const std::string_view size = rest.substr(0, colon);
    const std::string_view layout = colon == std::string_view::npos ? "horizon" : rest.substr(colon + 1);
    int s = 0;
    auto [end, ec] = std::from_chars(size.data(), size.data() + size.size(), s);
    if (size.empty() || ec != std::errc() || end != size.data() + size.size() || s < 1 || s > 10922 ||
        (layout != "horizon" && layout != "dice"))
      Fail(quoted, "bad cube spec: use cube:S (six SxS faces side by side) or cube:S:dice (4 x 3 faces)");
    return layout == "dice" ? Camera(4 * s, 3 * s, CubeModel{CubeLayout::Dice}) : Camera(6 * s, s, CubeModel{});
  }
  std::error_code ec;
  const std::filesystem::path path{std::string(spec)};
  if (!spec.empty() && std::filesystem::exists(path, ec)) return ReadCameraFile(path);

  std::string presets;
  for (const std::string& n : CameraPresetNames()) presets += (presets.empty() ? "" : ", ") + n;
  throw std::runtime_error("unknown " + quoted + ": not a preset (" + presets +
                           "), not equirect[:WxH] or cube:S[:dice], and no such file");
}

}  // namespace vircam
