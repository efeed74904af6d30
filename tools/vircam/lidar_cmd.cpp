// vircam lidar: a simulated spinning lidar's scans along a trajectory through a scene (docs/cli.md,
// docs/ground_truth.md "Lidar simulator").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "engine/core/lidar.h"
#include "engine/core/scene_io.h"
#include "engine/gpu/context.h"
#include "host/dataset/pose.h"
#include "host/lidar/lidar_scan.h"
#include "host/synth/scenes.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {

Runner AddLidarCommand(CLI::App& app) {
  struct Opts {
    std::string scene, trajectory, format = "hloc", frame = "camera", preset = "vlp16", out, device;
    double noise = NAN, dropout = NAN, max_range = NAN;
    uint64_t seed = 0;
    bool deskew = false;
    int batch = 8;
    JobCli job;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand("lidar", "Scans of a simulated spinning lidar along a trajectory through a scene (PLY per scan, exact poses)");
  cmd->add_option("--scene", o->scene, "a procedural scene (" + JoinNames(synth::SynthSceneNames(), ", ") +
                                           ") or a scene file (.gltf .glb, or a mesh .ply .obj ...)")->required();
  cmd->add_option("--trajectory", o->trajectory, "the sensor's poses, one per scan start (scan k moves from pose k to pose k+1)")
      ->required();
  cmd->add_option("--format", o->format, "the trajectory's format: 360loc (360loc-json or 360loc-txt by the extension), 360loc-json, 360loc-txt, hloc (default hloc)")
      ->check(CLI::IsMember(PoseFormatChoices()));
  cmd->add_option("--trajectory-frame", o->frame, "camera (default: the poses are a camera's, x right y down z forward; the lidar's axes are x forward y left z up) or lidar (the poses are the lidar's own)")
      ->check(CLI::IsMember({"camera", "lidar"}));
  cmd->add_option("--preset", o->preset, "the lidar: " + JoinNames(LidarPresetNames(), ", ") + " (default vlp16)")
      ->check(CLI::IsMember(LidarPresetNames()));
  cmd->add_option("--out", o->out, "output folder: writes <out>/lidar/ (scans/NNNNN.ply, poses.txt, lidar.json)")->required();
  cmd->add_option("--noise", o->noise, "range noise standard deviation in metres (default: the preset's)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--dropout", o->dropout, "probability that a return is lost, 0..1 (default 0)")->check(CLI::Range(0.0, 0.999999));
  cmd->add_option("--max-range", o->max_range, "maximum range in metres (default: the preset's)")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed, "noise seed (default 0; also the procedural scene's): the same seed gives the same bytes");
  cmd->add_flag("--deskew", o->deskew, "write points in the sensor frame at the scan's start (default: at their firing time, the raw motion-distorted cloud)");
  cmd->add_option("--batch", o->batch, "scans per GPU submission (default 8)")->check(CLI::Range(1, 256));
  o->job.Add(cmd, "scans");
  AddDeviceOption(cmd, o->device);
  return [o]() -> int {
    LidarRunOptions run{.model = LidarPreset(o->preset), .seed = o->seed, .deskew = o->deskew, .batch = o->batch};
    if (!std::isnan(o->noise)) run.model.range_noise_m = o->noise;
    if (!std::isnan(o->dropout)) run.model.dropout = o->dropout;
    if (!std::isnan(o->max_range)) run.model.max_range_m = o->max_range;
    AsUsage([&] { run.model.Check(); });
    Job job("lidar", o->job.Make(), "scans");
    job.summary().input = o->trajectory;
    const PoseList poses = ReadPoses(o->trajectory, PoseFormatFor(o->format, o->trajectory));
    if (poses.empty()) throw std::runtime_error(o->trajectory + ": the trajectory has no poses");
    Eigen::Isometry3d cam_from_lidar = Eigen::Isometry3d::Identity();
    if (o->frame == "camera") cam_from_lidar.linear() = LidarFromCameraAxes().transpose();
    std::vector<Eigen::Isometry3d> world_from_sensor;
    for (const NamedPose& p : poses) world_from_sensor.push_back(p.pose.world_from_cam() * cam_from_lidar);

    Scene scene;
    const std::vector<std::string> names = synth::SynthSceneNames();
    if (std::find(names.begin(), names.end(), o->scene) != names.end()) {
      scene = synth::MakeSynthScene(o->scene, o->seed).scene;
    } else {
      SceneFileStats ss;
      scene = ReadScene(o->scene, &ss);
    }
    std::printf("%s: %zu triangles; %s: %zu beams x %d columns at %g Hz, %zu scans\n", o->scene.c_str(),
                scene.mesh.triangle_count(), run.model.name.c_str(), size_t(run.model.beams()), run.model.columns,
                run.model.rate_hz, poses.size());
    gpu::Context ctx(CommandContextOptions(o->device));
    job.summary().device = ctx.info().name;
    const LidarScanner scanner(scene.mesh, TriangleAlbedo(scene), &ctx);
    WriteLidarRun(scanner, world_from_sensor, run, std::filesystem::path(o->out) / "lidar", job);
    const int status = job.Finish();
    std::printf("%s\n", job.summary().Line().c_str());
    return status;
  };
}

}  // namespace vircam::cli
