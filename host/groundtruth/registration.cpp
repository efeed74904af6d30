// Open3D's point-to-plane ICP behind registration.h. Compiled without AVX (host/groundtruth/
// CMakeLists.txt): Debian's libOpen3D is built for plain x86-64, whose 16-byte Eigen alignment the
// Eigen matrices passed across its API must share.
#include "host/groundtruth/registration.h"

#include <cmath>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include <open3d/geometry/BoundingVolume.h>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/RobustKernel.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>

#include "host/synth/textures.h"

namespace vircam::groundtruth {
namespace {

namespace o3d = open3d;
using o3d::geometry::PointCloud;

constexpr double kDeg = std::numbers::pi / 180;

PointCloud Cloud(const std::vector<Eigen::Vector3d>& points) {
  PointCloud c;
  c.points_ = points;
  return c;
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& motion, double s) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = Eigen::Quaterniond::Identity().slerp(s, Eigen::Quaterniond(motion.linear())).toRotationMatrix();
  m.translation() = s * motion.translation();
  return m;
}

std::vector<Eigen::Vector3d> Transformed(const std::vector<Eigen::Vector3d>& points, const Eigen::Isometry3d& t) {
  std::vector<Eigen::Vector3d> out(points.size());
  for (size_t i = 0; i < points.size(); ++i) out[i] = t * points[i];
  return out;
}

std::vector<Eigen::Vector3d> Thinned(const std::vector<Eigen::Vector3d>& points, double voxel) {
  if (voxel <= 0) return points;
  return Cloud(points).VoxelDownSample(voxel)->points_;
}

// The target points whose neighbourhood is a surface, with its normal. A spinning lidar's points
// lie on rings (2° apart on a VLP-16): far from the sensor a point's neighbours are all on its own
// ring, a line, whose PCA "normal" is any direction across it, and point-to-plane ICP then pulls
// along a made-up direction (a few cm of drift per scan, seen). So a point is kept only where
// the middle eigenvalue of its neighbours' covariance is at least kPlanarity of the largest.
constexpr double kPlanarity = 0.05;
PointCloud PlanarTarget(const std::vector<Eigen::Vector3d>& points, const IcpOptions& options) {
  const PointCloud cloud = Cloud(points);
  o3d::geometry::KDTreeFlann tree(cloud);
  PointCloud out;
  std::vector<int> idx;
  std::vector<double> d2;
  for (const Eigen::Vector3d& p : points) {
    if (tree.SearchHybrid(p, options.normal_radius, options.normal_neighbours, idx, d2) < 5) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int i : idx) mean += points[i];
    mean /= double(idx.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int i : idx) cov += (points[i] - mean) * (points[i] - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending eigenvalues
    if (!(eig.eigenvalues()(1) >= kPlanarity * eig.eigenvalues()(2))) continue;
    out.points_.push_back(p);
    out.normals_.push_back(eig.eigenvectors().col(0));
  }
  return out;
}

void CheckSizes(const std::vector<LidarScan>& scans, const PoseList& guess, double period, const MappingOptions& options) {
  if (const std::string why = options.Check(); !why.empty()) throw std::invalid_argument(why);
  if (scans.size() != guess.size())
    throw std::invalid_argument(std::to_string(scans.size()) + " scans but " + std::to_string(guess.size()) + " poses");
  if (scans.empty()) throw std::invalid_argument("no scans");
  if (options.deskew && !(period > 0)) throw std::invalid_argument("deskewing needs the scan period (lidar.json)");
}

// Registers one scan (world_from_sensor guess) to the map points near it.
IcpResult RegisterToMap(const std::vector<Eigen::Vector3d>& source, const PointCloud& map,
                        const Eigen::Isometry3d& world_from_sensor, const MappingOptions& options) {
  const Eigen::Vector3d c = world_from_sensor.translation();
  const Eigen::Vector3d r = Eigen::Vector3d::Constant(options.local_map_radius);
  const auto local = map.Crop(o3d::geometry::AxisAlignedBoundingBox(c - r, c + r));
  if (local->points_.size() < 10) throw std::runtime_error("the map has fewer than 10 points near the scan's guess");
  return AlignPointToPlane(source, local->points_, world_from_sensor, options.icp);
}

}  // namespace

std::string IcpOptions::Check() const {
  std::ostringstream s;
  if (max_correspondence.empty()) s << "no ICP stage (max_correspondence is empty); ";
  for (double d : max_correspondence)
    if (!(d > 0)) s << "an ICP correspondence distance must be > 0 (" << d << "); ";
  if (max_iterations < 1) s << "max_iterations must be >= 1; ";
  if (!(normal_radius > 0) || normal_neighbours < 3) s << "normals need a radius > 0 and >= 3 neighbours; ";
  if (!(source_voxel >= 0)) s << "source_voxel must be >= 0; ";
  std::string out = s.str();
  return out.empty() ? out : out.substr(0, out.size() - 2);
}

std::string MappingOptions::Check() const {
  std::string why = icp.Check();
  if (!(map_voxel > 0)) why += (why.empty() ? "" : "; ") + std::string("map_voxel must be > 0");
  if (!(local_map_radius > 0)) why += (why.empty() ? "" : "; ") + std::string("local_map_radius must be > 0");
  return why;
}

IcpResult AlignPointToPlane(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                            const Eigen::Isometry3d& initial, const IcpOptions& options) {
  if (const std::string why = options.Check(); !why.empty()) throw std::invalid_argument(why);
  if (source.empty() || target.empty()) throw std::invalid_argument("ICP needs two non-empty point clouds");
  PointCloud src = Cloud(Thinned(source, options.source_voxel));
  PointCloud dst = PlanarTarget(target, options);
  if (dst.points_.size() < 10) throw std::runtime_error("fewer than 10 target points lie on a surface (planar neighbourhood)");
  namespace reg = o3d::pipelines::registration;
  Eigen::Matrix4d t = initial.matrix();
  reg::RegistrationResult result;
  for (double d : options.max_correspondence) {
    // Tukey's loss at a third of the stage's distance: wrong pairs (an edge, a column, a surface
    // the other scan did not see) stop pulling.
    result = reg::RegistrationICP(src, dst, d, t,
                                  reg::TransformationEstimationPointToPlane(std::make_shared<reg::TukeyLoss>(d / 3)),
                                  reg::ICPConvergenceCriteria(1e-9, 1e-9, options.max_iterations));
    if (result.fitness_ > 0) t = result.transformation_;
  }
  IcpResult out;
  // Re-orthonormalise: ICP chains many small rotations.
  out.target_from_source.linear() = Eigen::Quaterniond(Eigen::Matrix3d(t.topLeftCorner<3, 3>())).normalized().toRotationMatrix();
  out.target_from_source.translation() = t.topRightCorner<3, 1>();
  out.fitness = result.fitness_;
  out.inlier_rmse = result.inlier_rmse_;
  return out;
}

Eigen::Isometry3d StepToNext(const PoseList& poses, size_t i) {
  if (poses.size() < 2) return Eigen::Isometry3d::Identity();
  const size_t a = std::min(i, poses.size() - 2);
  return poses[a].pose.cam_from_world() * poses[a + 1].pose.world_from_cam();
}

std::vector<Eigen::Vector3d> ToDouble(const LidarScan& scan) {
  std::vector<Eigen::Vector3d> out(scan.size());
  for (size_t i = 0; i < scan.size(); ++i) out[i] = scan.points[i].cast<double>();
  return out;
}

std::vector<Eigen::Vector3d> Deskew(const LidarScan& scan, const Eigen::Isometry3d& start_from_end, double period) {
  if (!(period > 0)) throw std::invalid_argument("Deskew: the scan period must be > 0");
  std::vector<Eigen::Vector3d> out(scan.size());
  for (size_t i = 0; i < scan.size(); ++i)
    out[i] = Interpolate(start_from_end, scan.time[i] / period) * scan.points[i].cast<double>();
  return out;
}

MappingResult MapScans(const std::vector<LidarScan>& scans, const PoseList& guess, double period,
                       const MappingOptions& options) {
  CheckSizes(scans, guess, period, options);
  MappingResult out;
  PointCloud map;
  Eigen::Isometry3d world_from_sensor = guess[0].pose.world_from_cam();
  for (size_t i = 0; i < scans.size(); ++i) {
    const std::vector<Eigen::Vector3d> points =
        options.deskew ? Deskew(scans[i], StepToNext(guess, i), period) : ToDouble(scans[i]);
    IcpResult icp;
    if (i == 0) {
      icp.fitness = 1;
    } else {
      world_from_sensor = world_from_sensor * StepToNext(guess, i - 1);
      try {
        icp = RegisterToMap(points, map, world_from_sensor, options);
      } catch (const std::exception& e) {
        throw std::runtime_error(guess[i].name + ": " + e.what());
      }
      world_from_sensor = icp.target_from_source;
    }
    out.poses.push_back({guess[i].name, Pose::FromWorldFromCam(world_from_sensor)});
    out.icp.push_back(icp);
    const auto added = Cloud(Thinned(Transformed(points, world_from_sensor), options.map_voxel));
    map += added;
    map = *map.VoxelDownSample(options.map_voxel);
  }
  out.map = map.points_;
  return out;
}

MappingResult LocalizeScans(const std::vector<LidarScan>& scans, const PoseList& guess, double period,
                            const std::vector<Eigen::Vector3d>& map, const MappingOptions& options) {
  CheckSizes(scans, guess, period, options);
  if (map.empty()) throw std::invalid_argument("the map is empty");
  MappingResult out;
  const PointCloud cloud = Cloud(map);
  for (size_t i = 0; i < scans.size(); ++i) {
    const std::vector<Eigen::Vector3d> points =
        options.deskew ? Deskew(scans[i], StepToNext(guess, i), period) : ToDouble(scans[i]);
    IcpResult icp;
    try {
      icp = RegisterToMap(points, cloud, guess[i].pose.world_from_cam(), options);
    } catch (const std::exception& e) {
      throw std::runtime_error(guess[i].name + ": " + e.what());
    }
    out.poses.push_back({guess[i].name, Pose::FromWorldFromCam(icp.target_from_source)});
    out.icp.push_back(icp);
  }
  out.map = map;
  return out;
}

namespace {

Eigen::Isometry3d RandomStep(synth::Rng& rng, double sigma_t, double sigma_r_deg) {
  Eigen::Vector3d w(rng.Normal(), rng.Normal(), rng.Normal());
  Eigen::Vector3d v(rng.Normal(), rng.Normal(), rng.Normal());
  w *= sigma_r_deg * kDeg;
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  d.translation() = sigma_t * v;
  return d;
}

void CheckPerturbation(double sigma_t, double sigma_r) {
  if (!(sigma_t >= 0) || !(sigma_r >= 0) || !std::isfinite(sigma_t) || !std::isfinite(sigma_r))
    throw std::invalid_argument("perturbation sigmas must be finite and >= 0");
}

}  // namespace

PoseList DriftingGuess(const PoseList& exact, double sigma_translation, double sigma_rotation_deg, uint64_t seed) {
  CheckPerturbation(sigma_translation, sigma_rotation_deg);
  PoseList out;
  synth::Rng rng(seed);
  Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i < exact.size(); ++i) {
    if (i == 0) {
      w = exact[0].pose.world_from_cam();
    } else {
      const Eigen::Isometry3d step = exact[i - 1].pose.cam_from_world() * exact[i].pose.world_from_cam();
      w = w * step * RandomStep(rng, sigma_translation, sigma_rotation_deg);
    }
    out.push_back({exact[i].name, Pose::FromWorldFromCam(w)});
  }
  return out;
}

PoseList PerturbedGuess(const PoseList& exact, double sigma_translation, double sigma_rotation_deg, uint64_t seed) {
  CheckPerturbation(sigma_translation, sigma_rotation_deg);
  PoseList out;
  synth::Rng rng(seed);
  for (const NamedPose& p : exact)
    out.push_back({p.name, Pose::FromWorldFromCam(p.pose.world_from_cam() * RandomStep(rng, sigma_translation, sigma_rotation_deg))});
  return out;
}

}  // namespace vircam::groundtruth
