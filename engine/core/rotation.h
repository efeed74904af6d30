#pragma once
// Rotations at the interfaces people type (docs/conventions.md):
//   c_from_v = Ry(yaw) * Rx(pitch) * Rz(roll), degrees, right-handed rotations about c's
//   y (down), x (right) and z (forward) axes. Positive yaw turns the view right (+z toward +x),
//   positive pitch tilts it up (+z toward -y), positive roll turns the camera's x axis toward +y.
//   (0, 0, 0) looks at an equirect panorama's centre column.
// For a remap, the rotation is the orientation of the output camera in the input camera's frame:
// input_from_output.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>
#include <string_view>

namespace vircam {

using Mat3 = Eigen::Matrix3d;

// c_from_v for a camera v with this yaw, pitch and roll (degrees) in frame c.
Mat3 RotationFromYawPitchRoll(double yaw_deg, double pitch_deg, double roll_deg);

// Rotation matrix of a unit quaternion (w, x, y, z); the quaternion is normalized first.
// Throws std::invalid_argument for a zero or non-finite quaternion.
Mat3 RotationFromQuaternion(double w, double x, double y, double z);

// The forms a rotation is typed in: at the command line (`--rotate Y,P,R`, `--quat W,X,Y,Z`) and
// in Python (rotate=, quat=, rotation=; docs/api.md).
enum class RotationForm {
  YawPitchRoll,  // yaw, pitch, roll in degrees (RotationFromYawPitchRoll)
  Quaternion,    // w, x, y, z, normalized first (RotationFromQuaternion)
  Matrix,        // a 3x3 rotation matrix, row after row
};
size_t RotationFormSize(RotationForm form);  // the count of numbers: 3, 4, 9

// The rotation given by `values` in `form`. Throws std::invalid_argument for a count other than
// RotationFormSize(form), a zero or non-finite quaternion, or a matrix that is not a rotation:
// "not a rotation matrix (max |R^T R - I| = E, det = D)" unless max |R^T R - I| <= 1e-4 and
// det > 0 (a typed matrix carries a few digits; it is used as given, not re-orthonormalized).
Mat3 RotationFromValues(RotationForm form, std::span<const double> values);

// The same from comma-separated numbers, as the command line takes them ("10,-5,0"); `what` names
// the option in the errors (std::invalid_argument): "--rotate '10,x,0': 'x' is not a number",
// "--quat '1,0': expected 4 comma-separated numbers".
Mat3 ParseRotation(RotationForm form, std::string_view text, std::string_view what);

}  // namespace vircam
