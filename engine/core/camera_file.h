#pragma once
// Camera files, presets and camera specs (docs/cameras.md).
//
// File form (YAML, 360Loc's camera_config/<name>.yaml; or JSON with the same keys):
//   model: double_sphere      # ours; optional: without it, xi + alpha -> double_sphere, else pinhole
//   imgw: 1280                # 360Loc's keys, in 360Loc's order
//   imgh: 1024
//   fx: 313.5
//   fy: 313.5
//   cx: 640
//   cy: 512
//   xi: -0.18                 # double_sphere
//   alpha: 0.59               # double_sphere, unified, extended_unified
//   fov: 195                  # ours; optional fov limit in degrees (Camera::fov_limit_deg)
// Model keys: equirect imgw imgh; pinhole + fx fy cx cy; double_sphere + xi alpha;
// kannala_brandt + k1 k2 k3 k4; unified + alpha; extended_unified + alpha beta;
// pinhole_radtan + k1 k2 p1 p2 k3 (OpenCV's distCoeffs); fov + w (radians).
// Unknown keys are ignored. An OpenCV-style `%YAML:1.0` first line is accepted.
//
// Errors are std::runtime_error whose message starts with the file (or origin) and says the reason:
//   "cams/bad.yaml: double_sphere camera: alpha must be in [0, 1] (alpha=1.500000)".
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/core/camera.h"

namespace vircam {

// Reads a .yaml / .yml or .json camera file (chosen by extension).
Camera ReadCameraFile(const std::filesystem::path& path);

// Writes a .yaml / .yml or .json camera file (chosen by extension), atomically: a temp file in the
// same directory renamed over `path` once complete. The directory must exist. Numbers are written
// in their shortest form that reads back to the same double, so write -> read is exact.
void WriteCameraFile(const std::filesystem::path& path, const Camera& camera);

// The YAML text WriteCameraFile writes, and its inverse. `origin` starts every error message.
std::string CameraToYaml(const Camera& camera);
Camera CameraFromYaml(std::string_view text, std::string_view origin);
// The same for JSON.
std::string CameraToJson(const Camera& camera);
Camera CameraFromJson(std::string_view text, std::string_view origin);

// The presets of the paper's Table 2, in this order: {"360", "pinhole", "fisheye1", "fisheye2",
// "fisheye3"}. Their text is assets/cameras/<name>.yaml, embedded in the library at build time.
std::vector<std::string> CameraPresetNames();
// nullopt if `name` is not a preset.
std::optional<Camera> CameraPreset(std::string_view name);
// The embedded text of a preset's file (with its comments), or nullopt.
std::optional<std::string_view> CameraPresetText(std::string_view name);

// A camera from what a user typed: a preset name, `equirect` (sized by default_equirect_size,
// {width, height}, e.g. the input panorama's), `equirect:WxH`, or the path of a camera file.
// Throws std::runtime_error saying which of these it tried.
Camera ResolveCamera(std::string_view spec,
                     std::optional<std::pair<int, int>> default_equirect_size = std::nullopt);

}  // namespace vircam
