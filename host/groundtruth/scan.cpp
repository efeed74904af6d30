#include "host/groundtruth/scan.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "host/io/atomic_file.h"

namespace vircam::groundtruth {
namespace {

namespace fs = std::filesystem;

// The one vertex layout the simulator writes (scan.h); 22 bytes a point.
constexpr const char* kProperties[][2] = {{"float", "x"},    {"float", "y"},         {"float", "z"},
                                          {"float", "time"}, {"float", "intensity"}, {"ushort", "ring"}};
constexpr size_t kPointBytes = 5 * 4 + 2;

[[noreturn]] void Fail(const fs::path& path, const std::string& why) {
  throw std::runtime_error(path.string() + ": " + why);
}

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Eigen::Isometry3d IsometryFromJson(const nlohmann::json& j, const fs::path& path) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (j.is_array() && j.size() == 4) {  // 4x4 row-major
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      if (!j[r].is_array() || j[r].size() != 4) Fail(path, "lidar_from_camera: expected a 4x4 matrix");
      for (int c = 0; c < 4; ++c) m(r, c) = j[r][c].get<double>();
    }
    const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
    if (!m.allFinite() || (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
        r.determinant() <= 0)
      Fail(path, "lidar_from_camera: not a rigid transform");
    t.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
    t.translation() = m.topRightCorner<3, 1>();
    return t;
  }
  if (j.is_object() && j.contains("rotation") && j.contains("translation")) {  // qw qx qy qz, t
    const auto& q = j["rotation"];
    const auto& v = j["translation"];
    if (!q.is_array() || q.size() != 4 || !v.is_array() || v.size() != 3)
      Fail(path, "lidar_from_camera: expected rotation [qw, qx, qy, qz] and translation [x, y, z]");
    Eigen::Quaterniond quat(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
    if (!std::isfinite(quat.norm()) || std::abs(quat.norm() - 1) > 1e-3)
      Fail(path, "lidar_from_camera: the rotation is not a unit quaternion");
    t.linear() = quat.normalized().toRotationMatrix();
    t.translation() = Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    if (!t.translation().allFinite()) Fail(path, "lidar_from_camera: non-finite translation");
    return t;
  }
  Fail(path, "lidar_from_camera: expected a 4x4 matrix or {rotation, translation}");
}

}  // namespace

LidarScan ReadScanPly(const fs::path& path) {
  const std::string bytes = ReadAll(path);
  const size_t end = bytes.find("end_header\n");
  if (bytes.rfind("ply\n", 0) != 0 || end == std::string::npos) Fail(path, "not a PLY file (no ply ... end_header)");
  std::istringstream header(bytes.substr(0, end));
  std::string line;
  size_t count = 0;
  bool seen_vertex = false, other_element = false;
  int property = 0;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      std::string format;
      words >> format;
      if (format != "binary_little_endian") Fail(path, "format " + format + ": only binary_little_endian scans are read");
    } else if (word == "element") {
      std::string name;
      long long n = -1;
      words >> name >> n;
      if (name == "vertex" && !seen_vertex && n >= 0) {
        seen_vertex = true;
        count = static_cast<size_t>(n);
      } else {
        other_element = true;
      }
    } else if (word == "property" && seen_vertex && !other_element) {
      std::string type, name;
      words >> type >> name;
      if (property >= 6 || type != kProperties[property][0] || name != kProperties[property][1])
        Fail(path, "vertex property \"" + type + " " + name +
                       "\": expected float x, float y, float z, float time, float intensity, ushort ring");
      ++property;
    }
  }
  if (!seen_vertex || property != 6)
    Fail(path, "no vertex element with float x, float y, float z, float time, float intensity, ushort ring");
  if (other_element) Fail(path, "a scan has only a vertex element");
  if (count == 0) Fail(path, "empty scan (0 points)");
  const size_t body = end + std::strlen("end_header\n");
  if (bytes.size() - body < count * kPointBytes)
    Fail(path, "truncated: " + std::to_string(count) + " points need " + std::to_string(count * kPointBytes) +
                   " bytes, the file has " + std::to_string(bytes.size() - body));
  LidarScan scan;
  scan.points.resize(count);
  scan.time.resize(count);
  scan.intensity.resize(count);
  scan.ring.resize(count);
  const char* p = bytes.data() + body;
  for (size_t i = 0; i < count; ++i, p += kPointBytes) {
    float v[5];
    std::memcpy(v, p, sizeof v);  // little-endian host (x86-64, aarch64)
    std::memcpy(&scan.ring[i], p + 20, 2);
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]) || !std::isfinite(v[3]))
      Fail(path, "point " + std::to_string(i) + " is not finite");
    scan.points[i] = {v[0], v[1], v[2]};
    scan.time[i] = v[3];
    scan.intensity[i] = v[4];
  }
  return scan;
}

void WriteScanPly(const fs::path& path, const LidarScan& scan) {
  const size_t n = scan.size();
  if (scan.time.size() != n || scan.intensity.size() != n || scan.ring.size() != n)
    throw std::invalid_argument(path.string() + ": a scan needs time, intensity and ring for every point");
  std::string out = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty float time\n"
                    "property float intensity\nproperty ushort ring\nend_header\n";
  const size_t body = out.size();
  out.resize(body + n * kPointBytes);
  char* p = out.data() + body;
  for (size_t i = 0; i < n; ++i, p += kPointBytes) {
    const float v[5] = {scan.points[i].x(), scan.points[i].y(), scan.points[i].z(), scan.time[i], scan.intensity[i]};
    std::memcpy(p, v, sizeof v);
    std::memcpy(p + 20, &scan.ring[i], 2);
  }
  WriteFileAtomic(path, std::as_bytes(std::span(out.data(), out.size())));
}

ScanFolder OpenScanFolder(const fs::path& dir) {
  ScanFolder folder;
  folder.dir = dir;
  const fs::path poses = dir / "poses.txt";
  if (!fs::is_directory(dir)) Fail(dir, "not a folder");
  if (!fs::exists(poses)) Fail(dir, "no poses.txt: a scan folder needs the scans' poses (hloc form, docs/ground_truth.md)");
  folder.poses = ReadPoses(poses, PoseFormat::Hloc);
  if (folder.poses.empty()) Fail(poses, "no poses");
  for (const NamedPose& p : folder.poses)
    if (!fs::exists(dir / p.name)) Fail(poses, "names " + p.name + ", which does not exist in " + dir.string());
  if (const fs::path lidar = dir / "lidar.json"; fs::exists(lidar)) {
    try {
      const nlohmann::json j = nlohmann::json::parse(ReadAll(lidar));
      for (const char* key : {"scan_period", "scan_period_s"})
        if (j.contains(key)) folder.scan_period = j[key].get<double>();
      if (j.contains("points_frame")) folder.points_frame = j["points_frame"].get<std::string>();
    } catch (const nlohmann::json::exception& e) {
      Fail(lidar, e.what());
    }
    if (!(folder.scan_period >= 0) || !std::isfinite(folder.scan_period)) Fail(lidar, "scan_period must be >= 0");
  }
  if (const fs::path rig = dir / "rig.json"; fs::exists(rig)) {
    try {
      const nlohmann::json j = nlohmann::json::parse(ReadAll(rig));
      if (!j.contains("lidar_from_camera")) Fail(rig, "no lidar_from_camera");
      folder.lidar_from_camera = IsometryFromJson(j["lidar_from_camera"], rig);
    } catch (const nlohmann::json::exception& e) {
      Fail(rig, e.what());
    }
  }
  return folder;
}

void WriteScanPoses(const fs::path& dir, const PoseList& poses) { WritePoses(dir / "poses.txt", poses, PoseFormat::Hloc); }

}  // namespace vircam::groundtruth
