#include "engine/core/rotation.h"

#include "engine/core/number_list.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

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

size_t RotationFormSize(RotationForm form) {
  switch (form) {
    case RotationForm::YawPitchRoll: return 3;
    case RotationForm::Quaternion: return 4;
    case RotationForm::Matrix: return 9;
  }
  return 0;
}

namespace {
std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
}  // namespace

Mat3 RotationFromValues(RotationForm form, std::span<const double> v) {
  if (v.size() != RotationFormSize(form))
    throw std::invalid_argument("a rotation of this form takes " + std::to_string(RotationFormSize(form)) +
                                " numbers, got " + std::to_string(v.size()));
  switch (form) {
    case RotationForm::YawPitchRoll: return RotationFromYawPitchRoll(v[0], v[1], v[2]);
    case RotationForm::Quaternion: return RotationFromQuaternion(v[0], v[1], v[2], v[3]);
    case RotationForm::Matrix: break;
  }
  Mat3 r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = v[size_t(i)];
  const double err = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (!(err <= 1e-4) || r.determinant() <= 0)
    throw std::invalid_argument("not a rotation matrix (max |R^T R - I| = " + Number(err) +
                                ", det = " + Number(r.determinant()) + ")");
  return r;
}

Mat3 ParseRotation(RotationForm form, std::string_view text, std::string_view what) {
  const std::string quoted = std::string(what) + " '" + std::string(text) + "': ";
  const std::vector<double> v = ParseNumberList(text, what);
  if (v.size() != RotationFormSize(form))
    throw std::invalid_argument(quoted + "expected " + std::to_string(RotationFormSize(form)) +
                                " comma-separated numbers");
  return RotationFromValues(form, v);
}

}  // namespace vircam
