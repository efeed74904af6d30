#include "host/groundtruth/scan.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "host/lidar/lidar_scan.h"

namespace vircam::groundtruth {
namespace {

namespace fs = std::filesystem;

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
  if (j.is_object() && j.contains("qw")) {  // vircam synth --lidar's form
    for (const char* k : {"qw", "qx", "qy", "qz", "tx", "ty", "tz"})
      if (!j.contains(k) || !j[k].is_number()) Fail(path, std::string("lidar_from_camera: no number ") + k);
    return IsometryFromJson({{"rotation", {j["qw"], j["qx"], j["qy"], j["qz"]}}, {"translation", {j["tx"], j["ty"], j["tz"]}}}, path);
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
  Fail(path, "lidar_from_camera: expected a 4x4 matrix, {qw, qx, qy, qz, tx, ty, tz} or {rotation, translation}");
}

}  // namespace

LidarScan ReadScan(const fs::path& path) {
  LidarScan scan = ReadLidarPly(path);
  if (scan.size() == 0) Fail(path, "empty scan (0 points)");
  for (size_t i = 0; i < scan.size(); ++i)
    if (!scan.points[i].allFinite() || !std::isfinite(scan.time[i])) Fail(path, "point " + std::to_string(i) + " is not finite");
  return scan;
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
