#include "host/groundtruth/trajectory_error.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Geometry>

namespace vircam::groundtruth {

ErrorStats Stats(std::vector<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  double sum = 0, sum2 = 0;
  for (double v : values) {
    sum += v;
    sum2 += v * v;
    s.max = std::max(s.max, v);
  }
  s.mean = sum / values.size();
  s.rmse = std::sqrt(sum2 / values.size());
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  s.median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  return s;
}

Eigen::Isometry3d AlignRigid(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& ref) {
  if (est.size() != ref.size() || est.empty()) throw std::invalid_argument("AlignRigid: needs two equal, non-empty point lists");
  Eigen::Isometry3d s = Eigen::Isometry3d::Identity();
  const size_t n = est.size();
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (size_t i = 0; i < n; ++i) {
    a.col(i) = est[i];
    b.col(i) = ref[i];
  }
  const Eigen::Vector3d ca = a.rowwise().mean(), cb = b.rowwise().mean();
  if (n < 3) {
    s.translation() = cb - ca;
    return s;
  }
  s.matrix() = Eigen::umeyama(a, b, false);
  return s;
}

TrajectoryError CompareTrajectories(const PoseList& estimate, const PoseList& reference, bool align, int delta) {
  if (delta < 1) throw std::invalid_argument("CompareTrajectories: delta must be >= 1");
  std::unordered_map<std::string, const Pose*> by_name;
  for (const NamedPose& p : reference) by_name[p.name] = &p.pose;
  std::vector<Eigen::Isometry3d> p_est, p_ref;  // world_from_sensor
  for (const NamedPose& e : estimate) {
    const auto it = by_name.find(e.name);
    if (it == by_name.end()) throw std::invalid_argument("no exact pose for \"" + e.name + "\"");
    p_est.push_back(e.pose.world_from_cam());
    p_ref.push_back(it->second->world_from_cam());
  }
  TrajectoryError out;
  out.aligned = align;
  std::vector<Eigen::Vector3d> c_est, c_ref;
  for (size_t i = 0; i < p_est.size(); ++i) {
    c_est.push_back(p_est[i].translation());
    c_ref.push_back(p_ref[i].translation());
  }
  if (align && !c_est.empty()) out.ref_from_est = AlignRigid(c_est, c_ref);
  std::vector<double> ate;
  for (size_t i = 0; i < c_est.size(); ++i) ate.push_back((out.ref_from_est * c_est[i] - c_ref[i]).norm());
  out.ate = Stats(std::move(ate));
  std::vector<double> rpe_t, rpe_r;
  for (size_t i = 0; i + delta < p_est.size(); ++i) {
    const Eigen::Isometry3d e = (p_ref[i].inverse() * p_ref[i + delta]).inverse() * (p_est[i].inverse() * p_est[i + delta]);
    rpe_t.push_back(e.translation().norm());
    rpe_r.push_back(Eigen::AngleAxisd(e.linear()).angle() * 180 / std::numbers::pi);
  }
  out.rpe_translation = Stats(std::move(rpe_t));
  out.rpe_rotation = Stats(std::move(rpe_r));
  return out;
}

}  // namespace vircam::groundtruth
