#pragma once
// Discovery of a 360Loc scene folder (docs/formats.md):
//
//   <scene>/camera_config/<camera>.yaml          intrinsics (ReadCameraFile), e.g. pinhole, fisheye1
//   <scene>/pose/*.txt                           360Loc txt poses (name x y z qw qx qy qz)
//   <scene>/mapping/<daytime_360_k>/             the reference sequence
//   <scene>/query_360/<time>_360_k/              360° queries
//   <scene>/query_<camera>/<time>_<camera>_k/    virtual-camera (crop) queries cut from query_360
// where each sequence folder holds camera_pose.json (name -> 4x4 camera-to-world) and image/.
//
// A sequence name is `<daytime|nighttime>_<camera>_<k>`: its time of day, its camera and an index.
// The camera must be that of its folder (360 in mapping/ and query_360/, <camera> in query_<camera>/).
// Camera names are letters and digits (360Loc's are 360, pinhole, fisheye1, fisheye2, fisheye3;
// others are accepted for generated query sets).
//
// Only what is present is listed: a scene with only mapping/ is fine, and query_<camera>/ sequences
// usually ship poses without images. Errors (std::runtime_error naming the path): a sequence folder
// whose name is malformed or names another camera, a sequence with images but no camera_pose.json,
// a path that is not a directory. A camera file ReadCameraFile rejects is kept in camera_errors. Entries whose name starts
// with '.' (hidden, and the temp files of atomic writes) and other files at any level are ignored.
// Nothing is read but directory listings and the camera files: pose files are read by ReadPoses.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/camera.h"

namespace vircam {

enum class Loc360Kind {
  Mapping,      // mapping/<seq>
  Query360,     // query_360/<seq>
  QueryCamera,  // query_<camera>/<seq>
};
// "mapping", "query_360", "query_camera": the kinds' names (Loc360Scene.find in Python).
std::string_view Loc360KindName(Loc360Kind kind);
std::vector<std::string_view> Loc360KindNames();  // in enum order
// Throws std::invalid_argument "kind 'NAME': use mapping, query_360 or query_camera" for any other name.
Loc360Kind Loc360KindFromName(std::string_view name);

enum class TimeOfDay { Day, Night };

std::string_view TimeOfDayName(TimeOfDay t);  // "day", "night"

// The parts of a sequence name: "nighttime_fisheye2_1" -> {Night, "fisheye2", 1}.
struct Loc360SequenceName {
  TimeOfDay time = TimeOfDay::Day;
  std::string camera;
  int index = 0;
};
// nullopt unless `name` is `<daytime|nighttime>_<camera>_<k>`, camera [A-Za-z0-9]+, k digits.
std::optional<Loc360SequenceName> ParseLoc360SequenceName(std::string_view name);

struct Loc360Sequence {
  Loc360Kind kind = Loc360Kind::Mapping;
  std::string group;   // the folder below the scene: "mapping", "query_360", "query_pinhole", ...
  std::string name;    // "daytime_360_0"
  std::string camera;  // "360", "pinhole", "fisheye1", ...
  TimeOfDay time = TimeOfDay::Day;
  int index = 0;
  std::filesystem::path dir;                               // <scene>/<group>/<name>
  std::optional<std::filesystem::path> camera_pose_json;   // dir/camera_pose.json, if present
  std::filesystem::path image_dir;                         // dir/image (it may not exist)
  std::vector<std::string> images;                         // image file names in image/, sorted
};

struct Loc360Scene {
  std::filesystem::path root;
  std::map<std::string, Camera> cameras;             // camera_config/<name>.yaml, by <name>
  // camera_config/<name>.yaml files that ReadCameraFile rejected, by <name>: the file and why. Not in `cameras`: the runs that need the camera fail its items with this reason,
  // the others go on (docs/formats.md).
  struct CameraFileError {
    std::filesystem::path file;
    std::string reason;  // ReadCameraFile's message without the file's name
    std::string message() const { return file.string() + ": " + reason; }
  };
  std::map<std::string, CameraFileError> camera_errors;
  std::vector<std::filesystem::path> pose_files;     // pose/*.txt, sorted
  std::vector<Loc360Sequence> sequences;             // sorted by (group, name): mapping, query_360, query_*

  // A camera by name: camera_config/<name>.yaml, else the preset of that name (camera_file.h).
  // Throws std::invalid_argument naming both places when it is neither, and with the file's
  // error when the file is there but bad (never the preset in its place).
  Camera CameraOrPreset(const std::string& name) const;
  // Why `name` is not in `cameras`: the file's error, else "<root>/camera_config/<name>.yaml: no
  // such camera file".
  std::string MissingCameraReason(const std::string& name) const;

  // The sequences of one kind (and, if given, one camera), in order.
  std::vector<const Loc360Sequence*> Find(Loc360Kind kind, std::string_view camera = {}) const;
};

// Images are regular files with extension .jpg .jpeg .png .exr .tif .tiff .bmp (any case), sorted
// by byte order of the name.
Loc360Scene OpenLoc360Scene(const std::filesystem::path& root);

}  // namespace vircam
