// Open3D's ScalableTSDFVolume behind tsdf.h. Compiled without AVX, as registration.cpp is.
#include "host/groundtruth/tsdf.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>

#include "host/io/atomic_file.h"

namespace vircam::groundtruth {
namespace {

namespace o3d = open3d;

// face_from_sensor for the six cube faces: +z, +x, -z, -x (turning about y), then -y, +y.
std::vector<Eigen::Matrix3d> CubeFaces() {
  std::vector<Eigen::Matrix3d> faces;
  for (int k = 0; k < 4; ++k) faces.push_back(Eigen::AngleAxisd(-k * M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix());
  faces.push_back(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix());
  faces.push_back(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix());
  return faces;
}

// Below this cosine between a pixel's ray and a point's normal, the splat is skipped.
constexpr double kMinCosine = 0.1;

// Per point, the normal of its neighbours within `radius` (Open3D's PCA); a point without
// neighbours gets the direction to the sensor (a splat facing it).
std::vector<Eigen::Vector3d> Normals(const std::vector<Eigen::Vector3d>& points, double radius) {
  o3d::geometry::PointCloud cloud;
  cloud.points_ = points;
  cloud.EstimateNormals(o3d::geometry::KDTreeSearchParamHybrid(radius, 30));
  std::vector<Eigen::Vector3d> normals = cloud.normals_;
  for (size_t i = 0; i < points.size(); ++i)
    if (!normals[i].allFinite() || normals[i].squaredNorm() < 0.5) normals[i] = -points[i].normalized();
  return normals;
}

o3d::geometry::Image FloatImage(int size) {
  o3d::geometry::Image im;
  im.Prepare(size, size, 1, 4);
  std::memset(im.data_.data(), 0, im.data_.size());
  return im;
}

}  // namespace

std::string TsdfOptions::Check() const {
  std::ostringstream s;
  if (!(voxel > 0) || !std::isfinite(voxel)) s << "the TSDF voxel must be > 0; ";
  if (!(truncation >= 0)) s << "the truncation must be >= 0; ";
  if (!(splat_deg > 0) || splat_deg > 20) s << "splat_deg must be in (0, 20]; ";
  if (!(normal_radius > 0)) s << "normal_radius must be > 0; ";
  if (face_size < 4 || face_size > 4096) s << "face_size must be in [4, 4096]; ";
  if (!(max_depth > 0)) s << "max_depth must be > 0; ";
  std::string out = s.str();
  return out.empty() ? out : out.substr(0, out.size() - 2);
}

Mesh FuseScans(const std::vector<std::vector<Eigen::Vector3d>>& points, const PoseList& poses,
               const TsdfOptions& options, FuseStats* stats) {
  if (const std::string why = options.Check(); !why.empty()) throw std::invalid_argument(why);
  if (points.size() != poses.size())
    throw std::invalid_argument(std::to_string(points.size()) + " scans but " + std::to_string(poses.size()) + " poses");
  // depth_sampling_stride 1: every pixel allocates its volume unit (a lidar's faces are sparse,
  // Open3D's default of every 4th pixel misses most points).
  o3d::pipelines::integration::ScalableTSDFVolume volume(options.voxel, options.Truncation(),
                                                         o3d::pipelines::integration::TSDFVolumeColorType::NoColor,
                                                         16, 1);
  const int n = options.face_size;
  const double f = n / 2.0;
  // Open3D puts pixel x's centre at u = x (it rounds a projection to the nearest pixel); vircam at
  // x + 0.5 (docs/conventions.md): its principal point is half a pixel less.
  const o3d::camera::PinholeCameraIntrinsic intrinsic(n, n, f, f, n / 2.0 - 0.5, n / 2.0 - 0.5);
  const std::vector<Eigen::Matrix3d> faces = CubeFaces();
  o3d::geometry::Image color;
  color.Prepare(n, n, 3, 1);
  std::memset(color.data_.data(), 128, color.data_.size());
  // The splat's radius in pixels at the face's centre (pixels shrink toward its edges: a
  // little more coverage there), and how far a splat may leave its point along the ray.
  const double splat = std::max(0.75, options.splat_deg * M_PI / 180 * f);
  const double gate = options.Truncation();
  FuseStats s;
  for (size_t i = 0; i < points.size(); ++i) {
    ++s.scans;
    s.points += points[i].size();
    const Eigen::Isometry3d sensor_from_world = poses[i].pose.cam_from_world();
    const std::vector<Eigen::Vector3d> normals = Normals(points[i], options.normal_radius);
    for (const Eigen::Matrix3d& face_from_sensor : faces) {
      o3d::geometry::Image depth = FloatImage(n);
      float* d = depth.PointerAs<float>();
      bool any = false;
      for (size_t j = 0; j < points[i].size(); ++j) {
        const Eigen::Vector3d& p_in_sensor = points[i][j];
        if (p_in_sensor.norm() > options.max_depth) continue;
        const Eigen::Vector3d p = face_from_sensor * p_in_sensor;
        if (p.z() <= 1e-6) continue;
        const double u = f * p.x() / p.z() + n / 2.0, v = f * p.y() / p.z() + n / 2.0;
        if (!(u > -splat && u < n + splat && v > -splat && v < n + splat)) continue;
        const Eigen::Vector3d normal = face_from_sensor * normals[j];
        const double np = normal.dot(p);
        for (int y = std::max(0, static_cast<int>(v - splat)); y < std::min(n, static_cast<int>(v + splat) + 1); ++y)
          for (int x = std::max(0, static_cast<int>(u - splat)); x < std::min(n, static_cast<int>(u + splat) + 1); ++x) {
            const double du = x + 0.5 - u, dv = y + 0.5 - v;
            if (du * du + dv * dv > splat * splat) continue;
            // The pixel centre's ray (z = 1) against the point's tangent plane.
            const Eigen::Vector3d ray((x + 0.5 - n / 2.0) / f, (y + 0.5 - n / 2.0) / f, 1.0);
            const double nr = normal.dot(ray);
            if (std::abs(nr) < kMinCosine * ray.norm()) continue;  // grazing: the plane says little
            const double z = np / nr;
            if (!(z > 0) || std::abs(z - p.z()) > gate) continue;
            float& px = d[y * n + x];
            if (px == 0 || z < px) px = static_cast<float>(z);
            any = true;
          }
      }
      if (!any) continue;
      const auto rgbd = o3d::geometry::RGBDImage::CreateFromColorAndDepth(color, depth, 1.0, options.max_depth, false);
      Eigen::Isometry3d face_from_world = sensor_from_world;
      face_from_world.linear() = face_from_sensor * sensor_from_world.linear();
      face_from_world.translation() = face_from_sensor * sensor_from_world.translation();
      volume.Integrate(*rgbd, intrinsic, face_from_world.matrix());
      ++s.faces_integrated;
    }
  }
  if (stats) *stats = s;
  const auto o3d_mesh = volume.ExtractTriangleMesh();
  if (o3d_mesh->triangles_.empty()) throw std::runtime_error("TSDF fusion gave no surface (no points in range?)");
  Mesh mesh;
  mesh.positions.reserve(o3d_mesh->vertices_.size());
  for (const Eigen::Vector3d& v : o3d_mesh->vertices_) mesh.positions.push_back(v.cast<float>());
  mesh.triangles.reserve(o3d_mesh->triangles_.size());
  for (const Eigen::Vector3i& t : o3d_mesh->triangles_)
    mesh.triangles.push_back({static_cast<uint32_t>(t[0]), static_cast<uint32_t>(t[1]), static_cast<uint32_t>(t[2])});
  return mesh;
}

void WriteMeshPly(const std::filesystem::path& path, const Mesh& mesh) {
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment vircam fuse (TSDF)\nelement vertex " +
                    std::to_string(mesh.vertex_count()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(mesh.triangle_count()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  const size_t body = out.size();
  out.resize(body + mesh.vertex_count() * 12 + mesh.triangle_count() * 13);
  char* p = out.data() + body;
  for (const Eigen::Vector3f& v : mesh.positions) {
    std::memcpy(p, v.data(), 12);
    p += 12;
  }
  for (const auto& t : mesh.triangles) {
    *p++ = 3;
    const int32_t idx[3] = {static_cast<int32_t>(t[0]), static_cast<int32_t>(t[1]), static_cast<int32_t>(t[2])};
    std::memcpy(p, idx, 12);
    p += 12;
  }
  WriteFileAtomic(path, std::as_bytes(std::span(out.data(), out.size())));
}

}  // namespace vircam::groundtruth
