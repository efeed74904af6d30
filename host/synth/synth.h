#pragma once
// `vircam synth`: a complete synthetic dataset in the 360Loc release layout (docs/synth.md,
// docs/formats.md), rendered with vircam's own renderer (engine/ops/render.h) from a procedural
// scene (host/synth/scenes.h) or a glTF file, with exact ground truth:
//
//   <out>/mapping/daytime_360_0/         image/<frame>.jpg   equirect references along the route,
//                                        depth/<frame>.exr   upright, at eye height, heading along it;
//                                        camera_pose.json    range in metres, 0 = no hit (docs/depth.md)
//   <out>/query_360/daytime_360_1/       360° day queries along another trajectory (offset to one
//   <out>/query_360/nighttime_360_1/     side of the route, another phase) / night ones (the other
//                                        side): random yaw, small pitch and roll; night = dim ambient,
//                                        the lamps' point lights, a colour shift and sensor noise
//   <out>/camera_config/<cam>.yaml       the four virtual cameras (360Loc's presets, scaled)
//   <out>/query_<cam>/<time>_<cam>_1/    crops of the 360° queries: camera_pose.json, image/<frame>_<j>.jpg,
//                                        rendered through host/views/crop.h (what `vircam crop` runs)
//   <out>/pose/*.txt                     360loc-txt: 360_mapping_gt.txt, query_gt_<cam>_<day|night>.txt
//                                        (names are paths from <out>, as hloc spells them)
//   <out>/lidar/                         with `lidar`: the rig's scans along the mapping route
//                                        (host/lidar/lidar_scan.h's folder) and rig.json (PlanLidarRig)
// and, if asked, <out>/scene/<name>.gltf (+ textures) of the procedural scene.
//
// Poses are exact: the images are rendered at the very poses the files give (camera_pose.json
// stores them to rounding, formats.md). Crops satisfy crop_from_world = crop_from_frame ·
// frame_from_world. Everything is a pure function of the options (seed included): the same
// options give a byte-identical dataset, whatever the machine's thread count.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "engine/core/camera.h"
#include "engine/ops/render.h"
#include "host/dataset/pose.h"
#include "host/jobs/job.h"
#include "host/views/query_sampling.h"
#include "host/synth/scenes.h"

namespace vircam {

namespace gpu {
class Context;
}

namespace synth {

struct SynthOptions {
  std::string scene = "atrium";  // atrium | concourse | hall, or a glTF file (.gltf / .glb)
  std::filesystem::path out;
  uint64_t seed = 0;
  int frames = 8;            // reference frames (mapping)
  int width = 512;           // equirect width; height = width / 2
  int queries = 0;           // 360° queries per sequence (day, night); 0: max(1, frames / 2)
  int crops_per_frame = 1;   // per camera and 360° query
  std::vector<std::string> cameras = {"pinhole", "fisheye1", "fisheye2", "fisheye3"};
  double camera_scale = 0;   // virtual cameras' size relative to the presets; 0: width / 2048
  RotationDistribution crop_rotation{RotationDistribution::Kind::YawPitchRoll, -10, 10, -5, 5};
  double query_pitch_deg = 5, query_roll_deg = 3;  // 360° queries: uniform in +-these
  double query_offset_m = 0;    // query trajectories' distance to the side of the route; 0: the scene's (0.7 m)
  float night_noise = 0.03f;    // sensor noise standard deviation at mid grey (display units 0..1)
  int jpeg_quality = 95;
  int batch = 4;                // frames per render submission
  bool write_gltf = false;      // also write <out>/scene/<name>.gltf
  // Which renderer: the GPU's (engine/ops/render.h Renderer), RenderCpu (the reference, on
  // `threads` threads, one frame each), or Auto: the GPU's where it is available, else RenderCpu.
  enum class Backend { Auto, Gpu, Cpu } backend = Backend::Auto;
  int threads = 0;              // RenderCpu threads; 0: hardware threads
  std::filesystem::path contact_sheet;  // if set, SynthContactSheet of the dataset is written here
  // The rig's lidar (a preset of engine/core/lidar.h, "" for none): <out>/lidar/ (PlanLidarRig).
  std::string lidar;
  double lidar_speed_mps = 1.2;  // the rig's walking speed along the mapping route
  void Check() const;           // throws std::invalid_argument
};

// One trajectory's poses (cam_from_world) with their frame names ("00000.jpg").
struct Trajectory {
  std::string sequence;   // "daytime_360_0"
  PoseList poses;
};
struct SynthPlan {
  Trajectory mapping, day, night;
};
// The three trajectories of a scene under `options` (frames, queries, seed, offsets, jitter).
SynthPlan PlanTrajectories(const SynthScene& scene, const SynthOptions& options);

// An upright equirect camera's cam_from_world at ground position (x, z), `height` above the floor,
// looking along heading `heading_rad` (0 = world +z, positive turns toward +x); y up world.
Pose UprightPose(const Vec2f& xz, float height, double heading_rad);

// The renderer's options for day and night in `scene`.
RenderOptions DayRenderOptions(const SynthScene& scene);
RenderOptions NightRenderOptions(const SynthScene& scene);
// The night camera: a colour shift toward sodium orange and signal-dependent noise (seeded by
// `seed` and `key`, the frame's name), on a U8 RGB image in place.
void ApplyNightSensor(Image& rgb, uint64_t seed, const std::string& key, float noise);

// A camera preset scaled by `scale` (image size rounded; focal and principal point scaled with it).
Camera ScaledPreset(const std::string& name, double scale);

// The rig of `--lidar` (docs/ground_truth.md, "The rig in vircam synth"): the 360° camera and a
// lidar fixed 0.15 m above it (lidar_from_camera: the axes of LidarFromCameraAxes, the camera
// 0.15 m below the lidar), carried along the mapping route at a constant walking speed: mapping
// frame k is taken at time frame_times_s[k] = (its arc length - frame 0's) / speed; between two
// frames the camera walks the route (its position at arc length frame 0's + speed * t, eye
// height) and turns from one frame's orientation to the next's (a slerp, engine/core/lidar.h
// InterpolatePose), and
// scans start every scan period from time 0 until one starts at or after the last frame's time,
// and one more, the rig standing at the last frame for them: every frame lies between two scan
// starts, and every scan is deskewed right (with the step to the next; the last, standing, with
// the step before it). So the rig's camera is at the mapping poses exactly at the frame times, and
// world_from_lidar = world_from_camera(t) * lidar_from_camera^-1.
struct LidarRig {
  Eigen::Isometry3d lidar_from_camera = Eigen::Isometry3d::Identity();
  double speed_mps = 0;
  std::vector<double> frame_times_s;               // one per mapping frame
  std::vector<Eigen::Isometry3d> world_from_lidar; // at each scan's start, scan j at j * period
};
LidarRig PlanLidarRig(const SynthScene& scene, const SynthOptions& options, const Trajectory& mapping,
                      double scan_period_s);

struct SynthSummary {
  std::string scene;        // the scene's name
  size_t mapping = 0, day = 0, night = 0;  // 360° frames written
  size_t crops = 0;         // virtual-camera crops written
  size_t scans = 0;         // lidar scans written (--lidar)
  size_t failures = 0;      // frames and crops that failed (their messages went to on_message)
  std::string renderer;     // "gpu" or "cpu": which one rendered the 360° frames
  double seconds = 0;
};

// Writes the dataset as a job (host/jobs/job.h) of one item per 360° frame, in the order day
// queries, night queries, references (so that a shard's 360° queries are the frames its crops are
// cut from, host/views/crop.h): a frame whose image (and depth map) exist is skipped unless the
// job's `force`, a shard renders its frames and their crops, and every shard writes the small
// files whole (pose files, camera files; the glTF scene: shard 0). A frame that cannot be written
// fails alone (job.Fail). `job` nullptr: a job of the default options (resume, one shard).
// Throws std::invalid_argument for bad options, std::runtime_error (naming the file) when the
// scene file cannot be read or a pose or camera file cannot be written.
SynthSummary Synthesize(const SynthOptions& options, gpu::Context& context,
                        const std::function<void(const std::string&)>& on_message = {}, Job* job = nullptr);

// A contact sheet (host/io/contact_sheet.h) of a written dataset, so a person sees it at a glance:
// row 1: reference 0 and its depth map (DepthPreview: near bright, far dark, no hit black);
// row 2: day 360° query 0 and the first day crop of every camera; row 3: the same by night.
Image SynthContactSheet(const std::filesystem::path& dataset, int tile_height = 192);

// The scene `options.scene` names: a procedural one, or a file read with ReadScene, walked as its
// "vircam_synth" block says (ReadSceneWalk, host/synth/scene_gltf.h; it must lie inside the
// mesh's bounds), else along a rectangle around the centre of the bounds at a quarter of their
// extent, eye height min(1.6, half the height) above the lowest point, walkable area the bounds;
// night lights: its point, spot and area lights. Throws std::runtime_error naming the file.
SynthScene LoadSynthScene(const SynthOptions& options);

}  // namespace synth
}  // namespace vircam
