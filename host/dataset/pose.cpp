#include "host/dataset/pose.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <span>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include <nlohmann/json.hpp>

#include "host/io/atomic_file.h"

namespace vircam {
namespace {

using Quat = Eigen::Quaterniond;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Limits of the checks on read (pose.h explains each).
constexpr double kQuatNormTolerance = 1e-3;
constexpr double kLastRowTolerance = 1e-6;
constexpr double kOrthonormalTolerance = 1e-4;
// A quaternion already unit to rounding is kept as written: normalizing again could move its last
// bits, and then hloc write -> read would not give back the same doubles.
constexpr double kUnitToRounding = 1e-14;

Quat Normalized(const Quat& q) {
  return std::abs(q.squaredNorm() - 1.0) <= kUnitToRounding ? q : q.normalized();
}

// A rotation matrix (orthonormal to rounding, det > 0) as a unit quaternion with w >= 0.
Quat QuaternionFromMatrix(const Mat3& r) {
  Quat q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

std::string FormatDouble(double v) {
  if (v == 0) v = 0.0;  // "0", not "-0": the sign of a zero carries nothing in a pose
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);  // shortest form that reads back exactly
  return std::string(buf, ec == std::errc() ? end : buf);
}

// The whole of `s` as a finite double; accepts a leading '+'.
enum class NumberError { None, NotANumber, NotFinite };
NumberError ParseDouble(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size()) return NumberError::NotANumber;
  return std::isfinite(v) ? NumberError::None : NumberError::NotFinite;
}

// (Built by appending: `"literal" + std::string&&` trips GCC 12's -Wrestrict false positive.)
std::string Quoted(std::string_view s) {
  std::string q(1, '"');
  q.append(s);
  q += '"';
  return q;
}

std::string ReadWholeFile(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path.string() + ": cannot open: " + std::strerror(errno));
  std::ostringstream s;
  s << f.rdbuf();
  if (f.bad()) throw std::runtime_error(path.string() + ": read error");
  return s.str();
}

// ---- text formats ----

struct TextLayout {
  const char* fields;  // for messages
  const char* other;   // the format most often named by mistake
};
TextLayout LayoutOf(PoseFormat f) {
  if (f == PoseFormat::Loc360Txt) return {"name x y z qw qx qy qz", "hloc"};
  return {"name qw qx qy qz tx ty tz", "360loc-txt"};
}

// `bad` (ReadPosesKeepingBad): an entry whose numbers cannot be a pose is kept with an identity pose
// and its reason in bad->back(); without it, such an entry throws like any other error.
PoseList PosesFromTextLines(std::string_view text, PoseFormat format, std::string_view origin,
                            std::vector<std::string>* bad = nullptr) {
  const TextLayout layout = LayoutOf(format);
  PoseList poses;
  std::unordered_map<std::string, size_t> line_of_name;
  size_t line_no = 0, good = 0;
  std::string first_norm_error;
  while (!text.empty()) {
    ++line_no;
    const size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
    auto fail = [&](const std::string& reason) -> void {
      throw std::runtime_error(std::string(origin) + ":" + std::to_string(line_no) + ": " + reason);
    };

    std::vector<std::string_view> fields;
    for (size_t i = 0; i < line.size();) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
      if (j > i) fields.push_back(line.substr(i, j - i));
      i = j;
    }
    if (fields.empty() || fields[0].front() == '#') continue;
    if (fields.size() != 8)
      fail("expected 8 fields (" + std::string(layout.fields) + "), got " + std::to_string(fields.size()));

    std::string name(fields[0]);
    std::string wrong;  // why this entry's numbers cannot be a pose
    auto reject = [&](const std::string& reason) {
      if (!bad) fail(reason);
      if (wrong.empty()) wrong = "line " + std::to_string(line_no) + " (" + Quoted(name) + "): " + reason;
    };
    std::array<double, 7> v{};
    for (size_t k = 0; k < 7; ++k) {
      const NumberError e = ParseDouble(fields[k + 1], v[k]);
      if (e == NumberError::NotANumber)
        fail("field " + std::to_string(k + 2) + " is not a number: " + Quoted(fields[k + 1]));
      if (e == NumberError::NotFinite)
        reject("field " + std::to_string(k + 2) + " is not a finite number: " + Quoted(fields[k + 1]));
    }
    const bool loc360 = format == PoseFormat::Loc360Txt;
    const Quat q = loc360 ? Quat(v[3], v[4], v[5], v[6]) : Quat(v[0], v[1], v[2], v[3]);
    const double norm = q.norm();
    if (!wrong.empty()) {
    } else if (norm == 0) {
      reject("zero quaternion");
    } else if (std::abs(norm - 1) > kQuatNormTolerance) {
      const std::string reason = "quaternion (qw qx qy qz) has norm " + FormatDouble(norm) + ", not 1: is this a " +
                                 layout.other + " file? (fields: " + layout.fields + ")";
      if (first_norm_error.empty()) first_norm_error = std::string(origin) + ":" + std::to_string(line_no) + ": " + reason;
      reject(reason);
    }

    if (auto [it, fresh] = line_of_name.emplace(name, line_no); !fresh)
      fail("duplicate name " + Quoted(name) + " (first on line " + std::to_string(it->second) + ")");
    const Pose pose = !wrong.empty() ? Pose{}
                      : loc360       ? Pose::FromWorldFromCam(Normalized(q), Vec3(v[0], v[1], v[2]))
                                     : Pose{Normalized(q), Vec3(v[4], v[5], v[6])};
    good += wrong.empty();
    poses.push_back({std::move(name), pose});
    if (bad) bad->push_back(std::move(wrong));
  }
  // No entry good and a quaternion off norm: the other text format named by mistake, an error of
  // the file, not of its entries.
  if (good == 0 && !first_norm_error.empty()) throw std::runtime_error(first_norm_error);
  return poses;
}

std::string PosesToTextLines(const PoseList& poses, PoseFormat format) {
  std::string out;
  for (const auto& [name, pose] : poses) {
    std::array<double, 7> v{};
    if (format == PoseFormat::Loc360Txt) {
      const Vec3 c = pose.center_in_world();
      const Quat q = pose.rotation.conjugate();  // world_from_cam; conjugation is exact
      v = {c.x(), c.y(), c.z(), q.w(), q.x(), q.y(), q.z()};
    } else {
      const Quat& q = pose.rotation;
      const Vec3& t = pose.translation;
      v = {q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()};
    }
    out += name;
    for (double x : v) {
      out += ' ';
      out += FormatDouble(x);
    }
    out += '\n';
  }
  return out;
}

// ---- 360Loc camera_pose.json ----

size_t LineOfByte(std::string_view text, size_t byte) {
  byte = std::min(byte, text.size());
  size_t line = 1;
  for (size_t i = 0; i < byte; ++i) line += text[i] == '\n';
  return line;
}

PoseList PosesFromJson(std::string_view text, std::string_view origin, std::vector<std::string>* bad = nullptr) {
  using Json = nlohmann::ordered_json;  // keeps the file's order
  // nlohmann keeps the last of duplicate keys silently; the callback sees every top-level key.
  std::unordered_set<std::string> seen;
  std::string duplicate;
  auto on_event = [&](int depth, Json::parse_event_t event, Json& parsed) {
    if (depth == 1 && event == Json::parse_event_t::key && duplicate.empty()) {
      const std::string& key = parsed.get_ref<const std::string&>();
      if (!seen.insert(key).second) duplicate = key;
    }
    return true;
  };
  Json root;
  try {
    root = Json::parse(text.begin(), text.end(), on_event);
  } catch (const Json::parse_error& e) {
    throw std::runtime_error(std::string(origin) + ":" + std::to_string(LineOfByte(text, e.byte)) +
                             ": not valid JSON: " + e.what());
  } catch (const Json::exception& e) {  // e.g. a number too large for a double (no position given)
    throw std::runtime_error(std::string(origin) + ": not valid JSON: " + e.what());
  }
  const std::string where(origin);
  if (!root.is_object())
    throw std::runtime_error(where + ": expected a JSON object {name: 4x4 camera-to-world matrix}, got " +
                             root.type_name());
  if (!duplicate.empty()) throw std::runtime_error(where + ": duplicate entry " + Quoted(duplicate));

  PoseList poses;
  poses.reserve(root.size());
  for (const auto& item : root.items()) {
    // Not a structured binding: clang 14 (the fuzz build, tools/fuzz.sh) cannot capture one in a lambda.
    const std::string& name = item.key();
    const Json& value = item.value();
    auto fail = [&](const std::string& reason) -> void {
      throw std::runtime_error(where + ": entry " + Quoted(name) + ": " + reason);
    };
    if (name.empty()) fail("empty name");
    Eigen::Matrix4d m;
    bool shape_ok = value.is_array() && value.size() == 4;
    for (size_t r = 0; shape_ok && r < 4; ++r) {
      const Json& row = value[r];
      shape_ok = row.is_array() && row.size() == 4;
      for (size_t c = 0; shape_ok && c < 4; ++c) {
        shape_ok = row[c].is_number();
        if (shape_ok) m(r, c) = row[c].get<double>();
      }
    }
    if (!shape_ok) fail("expected a 4x4 matrix (4 rows of 4 numbers), got " + value.dump());
    // The checks of the numbers: the first that fails is the entry's reason.
    std::string wrong;
    const Eigen::RowVector4d last = m.row(3);
    const Mat3 r = m.topLeftCorner<3, 3>();
    const double off = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
    if (!m.allFinite()) {
      wrong = "matrix has a non-finite number";
    } else if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > kLastRowTolerance) {
      wrong = "last row must be 0 0 0 1, got " + FormatDouble(last[0]) + " " + FormatDouble(last[1]) + " " +
              FormatDouble(last[2]) + " " + FormatDouble(last[3]);
    } else if (off > kOrthonormalTolerance) {
      wrong = "rotation is not orthonormal (max |R^T R - I| = " + FormatDouble(off) + ")";
    } else if (r.determinant() <= 0) {
      wrong = "rotation has determinant " + FormatDouble(r.determinant()) + " (a reflection)";
    }
    if (!wrong.empty() && !bad) fail(wrong);
    poses.push_back({name, wrong.empty() ? Pose::FromWorldFromCam(QuaternionFromMatrix(r), m.topRightCorner<3, 1>()) : Pose{}});
    if (bad) bad->push_back(wrong.empty() ? wrong : "entry " + Quoted(name) + ": " + wrong);
  }
  return poses;
}

std::string PosesToJson(const PoseList& poses) {
  if (poses.empty()) return "{}\n";
  // One entry a line: diffable, and still what json.load (360Loc's reader) takes.
  std::string out = "{\n";
  for (size_t i = 0; i < poses.size(); ++i) {
    std::string key;
    try {
      key = nlohmann::json(poses[i].name).dump();  // quotes and escapes
    } catch (const nlohmann::json::exception& e) {
      throw std::invalid_argument("pose name " + Quoted(poses[i].name) + " cannot be written as JSON: " + e.what());
    }
    const Eigen::Isometry3d w = poses[i].pose.world_from_cam();
    out += "  " + key + ": [";
    for (int r = 0; r < 4; ++r) {
      out += r ? ", [" : "[";
      for (int c = 0; c < 4; ++c) out += (c ? ", " : "") + FormatDouble(w.matrix()(r, c));
      out += "]";
    }
    out += i + 1 < poses.size() ? "],\n" : "]\n";
  }
  return out + "}\n";
}

void CheckWritable(const PoseList& poses, PoseFormat format) {
  std::unordered_set<std::string_view> names;
  for (const auto& [name, pose] : poses) {
    if (name.empty()) throw std::invalid_argument("pose with an empty name");
    if (!names.insert(name).second) throw std::invalid_argument("duplicate pose name " + Quoted(name));
    if (format != PoseFormat::Loc360Json &&
        (name.find_first_of(" \t\r\n") != std::string::npos || name.front() == '#'))
      throw std::invalid_argument("pose name " + Quoted(name) + " has whitespace or starts with '#': " +
                                  "the " + std::string(PoseFormatName(format)) + " format cannot hold it");
    if (!pose.rotation.coeffs().allFinite() || !pose.translation.allFinite())
      throw std::invalid_argument("pose " + Quoted(name) + " has a non-finite number");
  }
}

}  // namespace

Eigen::Isometry3d Pose::cam_from_world() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation.toRotationMatrix();
  t.translation() = translation;
  return t;
}

Eigen::Isometry3d Pose::world_from_cam() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation.toRotationMatrix().transpose();
  t.translation() = center_in_world();
  return t;
}

Eigen::Vector3d Pose::center_in_world() const { return -(rotation.toRotationMatrix().transpose() * translation); }

Pose Pose::FromCamFromWorld(const Eigen::Isometry3d& cam_from_world) {
  return Pose{QuaternionFromMatrix(cam_from_world.linear()), cam_from_world.translation()};
}

Pose Pose::FromWorldFromCam(const Eigen::Isometry3d& world_from_cam) {
  return FromWorldFromCam(QuaternionFromMatrix(world_from_cam.linear()), world_from_cam.translation());
}

Pose Pose::FromWorldFromCam(const Eigen::Quaterniond& world_from_cam_rotation,
                            const Eigen::Vector3d& center_in_world) {
  Pose p;
  p.rotation = world_from_cam_rotation.conjugate();
  p.translation = -(p.rotation.toRotationMatrix() * center_in_world);
  return p;
}

PoseFormat PoseFormatFromName(std::string_view name) {
  for (PoseFormat f : {PoseFormat::Loc360Json, PoseFormat::Loc360Txt, PoseFormat::Hloc})
    if (name == PoseFormatName(f)) return f;
  throw std::invalid_argument("unknown pose format " + Quoted(name) + " (use 360loc-json, 360loc-txt or hloc)");
}

std::string_view PoseFormatName(PoseFormat format) {
  switch (format) {
    case PoseFormat::Loc360Json: return "360loc-json";
    case PoseFormat::Loc360Txt: return "360loc-txt";
    case PoseFormat::Hloc: return "hloc";
  }
  return "?";
}

PoseList PosesFromText(std::string_view text, PoseFormat format, std::string_view origin) {
  if (format == PoseFormat::Loc360Json) return PosesFromJson(text, origin);
  return PosesFromTextLines(text, format, origin);
}

std::string PosesToText(const PoseList& poses, PoseFormat format) {
  CheckWritable(poses, format);
  return format == PoseFormat::Loc360Json ? PosesToJson(poses) : PosesToTextLines(poses, format);
}

PoseList ReadPoses(const std::filesystem::path& path, PoseFormat format) {
  return PosesFromText(ReadWholeFile(path), format, path.string());
}

PoseList ReadPosesKeepingBad(const std::filesystem::path& path, PoseFormat format, std::vector<std::string>& bad) {
  bad.clear();
  const std::string text = ReadWholeFile(path);
  return format == PoseFormat::Loc360Json ? PosesFromJson(text, path.string(), &bad)
                                          : PosesFromTextLines(text, format, path.string(), &bad);
}

void WritePoses(const std::filesystem::path& path, const PoseList& poses, PoseFormat format) {
  const std::string text = PosesToText(poses, format);
  WriteFileAtomic(path, std::as_bytes(std::span(text.data(), text.size())));
}

}  // namespace vircam
