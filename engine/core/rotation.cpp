#include "engine/core/rotation.h"

#include <cmath>
#include <stdexcept>

namespace vircam {

Mat3 RotationFromYawPitchRoll(double yaw_deg, double pitch_deg, double roll_deg) {
  const double k = M_PI / 180.0;
  using Eigen::AngleAxisd;
  return (AngleAxisd(yaw_deg * k, Eigen::Vector3d::UnitY()) * AngleAxisd(pitch_deg * k, Eigen::Vector3d::UnitX()) *
          AngleAxisd(roll_deg * k, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Mat3 RotationFromQuaternion(double w, double x, double y, double z) {
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-12) throw std::invalid_argument("quaternion must be finite and non-zero");
  return q.normalized().toRotationMatrix();
}

}  // namespace vircam
