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

namespace vircam {

using Mat3 = Eigen::Matrix3d;

// c_from_v for a camera v with this yaw, pitch and roll (degrees) in frame c.
Mat3 RotationFromYawPitchRoll(double yaw_deg, double pitch_deg, double roll_deg);

// Rotation matrix of a unit quaternion (w, x, y, z); the quaternion is normalized first.
// Throws std::invalid_argument for a zero or non-finite quaternion.
Mat3 RotationFromQuaternion(double w, double x, double y, double z);

}  // namespace vircam
