#pragma once
// Camera poses and the pose files of 360Loc and hloc (docs/formats.md).
//
// A Pose is cam_from_world (docs/conventions.md): p_in_cam = rotation * p_in_world + translation, camera
// axes x right, y down, z forward. This is COLMAP's / hloc's own form, so the hloc format maps onto
// it without arithmetic; the 360Loc forms store world_from_cam (the centre and the camera-to-world
// rotation) and are converted on read and write.
//
// The three file formats, always named by the caller (never guessed from the content or the name):
//   Loc360Json  camera_pose.json  {"name": [[r00, r01, r02, x], [r10, ...], [r20, ...], [0, 0, 0, 1]]}
//                                 4x4 world_from_cam (camera-to-world), row-major; (x, y, z) = centre
//   Loc360Txt   pose/*.txt        name x y z qw qx qy qz    centre + world_from_cam rotation
//   Hloc        hloc / COLMAP     name qw qx qy qz tx ty tz cam_from_world rotation + translation
//
// Reading checks everything and throws std::runtime_error with the place and the reason:
//   text formats  "poses.txt:7: expected 8 fields (name x y z qw qx qy qz), got 7"
//   json          "camera_pose.json: entry \"a.jpg\": rotation is not orthonormal (...)"
// Text formats: fields are separated by spaces or tabs; blank lines and lines whose first non-space
// character is '#' are skipped. Quaternions are normalized, but one whose norm is off 1 by more than
// 1e-3 is rejected: files store unit quaternions, so such a norm means a misread line (most often
// the other text format named by mistake: its translation lands in the quaternion's slots).
// Json: the 4x4's last row must be 0 0 0 1 within 1e-6, and its rotation orthonormal within 1e-4
// (max |R^T R - I|) with det > 0; it is then made exactly a rotation through a unit quaternion.
// A duplicate name is an error in every format. Entries keep the file's order.
//
// Writing is atomic (host/io/atomic_file.h) and writes numbers in their shortest round-trip form, so
// hloc write -> read gives back the very same doubles; Loc360Txt gives back the same rotation and
// the centre to rounding (c = -R^T t), Loc360Json both to rounding (matrix <-> quaternion), i.e. a
// few units in the last place.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vircam {

struct Pose {
  // cam_from_world: p_in_cam = rotation * p_in_world + translation. `rotation` is a unit quaternion.
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Isometry3d cam_from_world() const;
  Eigen::Isometry3d world_from_cam() const;
  // The camera centre, world_from_cam's translation: -R^T t.
  Eigen::Vector3d center_in_world() const;

  // From cam_from_world (its linear part must be a rotation; it is turned into a unit quaternion).
  static Pose FromCamFromWorld(const Eigen::Isometry3d& cam_from_world);
  // From world_from_cam, the 360Loc form: camera-to-world rotation and camera centre.
  static Pose FromWorldFromCam(const Eigen::Isometry3d& world_from_cam);
  static Pose FromWorldFromCam(const Eigen::Quaterniond& world_from_cam_rotation,
                               const Eigen::Vector3d& center_in_world);
};

struct NamedPose {
  std::string name;  // the image name as the file spells it, e.g. "00123.jpg"
  Pose pose;
};
using PoseList = std::vector<NamedPose>;  // in file order

enum class PoseFormat { Loc360Json, Loc360Txt, Hloc };

// "360loc-json", "360loc-txt", "hloc" (what the command line takes); throws std::invalid_argument
// listing the names for anything else.
PoseFormat PoseFormatFromName(std::string_view name);
std::string_view PoseFormatName(PoseFormat format);

PoseList ReadPoses(const std::filesystem::path& path, PoseFormat format);
// As ReadPoses, but an entry whose numbers cannot be a pose (a non-finite number, a quaternion
// whose norm is not 1, a 4x4 that is not a rotation) does not fail the file: it keeps its place
// with an identity pose and bad[i] says why ("line 7 (\"a.jpg\"): field 2 is not a finite
// number: \"nan\"", "entry \"a.jpg\": rotation is not orthonormal (...)"; "" for a good entry).
// What makes the file itself unreadable (not JSON, a wrong field count, a field that is no
// number, a duplicate name; in the text formats, no good entry and a quaternion off norm: the
// other format named) still throws. For the jobs of one item per pose (depth, render): that
// pose fails by name, the others go on.
PoseList ReadPosesKeepingBad(const std::filesystem::path& path, PoseFormat format, std::vector<std::string>& bad);
// Names must be unique; in the text formats they must also be non-empty and free of whitespace,
// and must not start with '#', so the file reads back (std::invalid_argument otherwise, before
// anything is written).
void WritePoses(const std::filesystem::path& path, const PoseList& poses, PoseFormat format);

// The same on text; `origin` (a path, usually) starts every error message.
PoseList PosesFromText(std::string_view text, PoseFormat format, std::string_view origin);
std::string PosesToText(const PoseList& poses, PoseFormat format);

}  // namespace vircam
