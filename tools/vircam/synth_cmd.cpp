// vircam synth: a synthetic 360Loc-layout dataset with exact ground truth (docs/cli.md, docs/synth.md).
#include <cstdio>
#include <memory>
#include <string>

#include "engine/core/lidar.h"
#include "engine/gpu/context.h"
#include "host/synth/synth.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {

Runner AddSynthCommand(CLI::App& app) {
  struct Opts {
    synth::SynthOptions s;
    std::string out, device, renderer = "auto", contact_sheet;
    std::vector<std::string> cameras = {"pinhole", "fisheye1", "fisheye2", "fisheye3"};
    JobCli job;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand("synth", "render a synthetic 360Loc-layout dataset (references + depth, day/night queries, crops)");
  cmd->add_option("--scene", o->s.scene, "atrium (default), concourse, hall, hall-periodic, or a glTF file");
  cmd->add_option("--out", o->out, "the dataset folder to write")->required();
  cmd->add_option("--seed", o->s.seed, "random seed (default 0): the same seed gives the same bytes");
  cmd->add_option("--frames", o->s.frames, "reference (mapping) frames (default 8)")->check(CLI::Range(1, 100000));
  cmd->add_option("--width", o->s.width, "equirect width in pixels, even (default 512; height = width / 2)")
      ->check(CLI::Range(16, 16384));
  cmd->add_option("--queries", o->s.queries, "360° queries per sequence, day and night (default frames / 2, at least 1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--crops", o->s.crops_per_frame, "crops per 360° query and virtual camera (default 1)")
      ->check(CLI::NonNegativeNumber);
  AddListOption(cmd, "--cameras", o->cameras, "virtual cameras, comma-separated (default pinhole,fisheye1,fisheye2,fisheye3; '' for none)");
  cmd->add_option("--camera-scale", o->s.camera_scale, "virtual cameras' size relative to their presets (default width / 2048)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--night-noise", o->s.night_noise, "night sensor noise at mid grey, 0..1 (default 0.03)")->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--quality", o->s.jpeg_quality, "JPEG quality 1..100 (default 95)")->check(CLI::Range(1, 100));
  cmd->add_option("--batch", o->s.batch, "frames per render submission (default 4)")->check(CLI::PositiveNumber);
  cmd->add_option("--renderer", o->renderer, "auto (default: the GPU renderer where available, else the CPU one), gpu, cpu")
      ->check(CLI::IsMember({"auto", "gpu", "cpu"}));
  cmd->add_option("--threads", o->s.threads, "CPU renderer threads (default: one per hardware thread)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--contact-sheet", o->contact_sheet, "also write a contact sheet (reference, depth, day/night query, one crop per camera) to this image file");
  cmd->add_flag("--gltf", o->s.write_gltf, "also write the scene as <out>/scene/<name>.gltf with PNG textures");
  cmd->add_option("--lidar", o->s.lidar, "also carry a lidar (" + JoinNames(LidarPresetNames(), ", ") +
                                            ") 0.15 m above the 360° camera along the mapping route: <out>/lidar/ (scans, poses, rig.json)")
      ->check(CLI::IsMember(LidarPresetNames()));
  cmd->add_option("--lidar-speed", o->s.lidar_speed_mps, "the rig's walking speed in m/s (default 1.2): scans every 0.1 s along the route")
      ->check(CLI::Range(0.01, 100.0));
  o->job.Add(cmd, "360° frames (day queries, night queries, then references)");
  AddDeviceOption(cmd, o->device);
  return [o]() -> int {
    o->s.out = o->out;
    o->s.contact_sheet = o->contact_sheet;
    o->s.backend = o->renderer == "gpu"   ? synth::SynthOptions::Backend::Gpu
                   : o->renderer == "cpu" ? synth::SynthOptions::Backend::Cpu
                                          : synth::SynthOptions::Backend::Auto;
    o->s.cameras = NonEmpty(o->cameras);
    AsUsage([&] { o->s.Check(); });
    const JobOptions jo = o->job.Make();
    if (jo.shard.count > 1 && !o->contact_sheet.empty())
      throw UsageError("--contact-sheet needs the whole dataset: run it without --shard");
    Job job("synth", jo, "frames");
    gpu::Context ctx(CommandContextOptions(o->device));
    const synth::SynthSummary s =
        synth::Synthesize(o->s, ctx, [](const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); }, &job);
    std::printf("vircam synth: %s -> %s: %zu references (with depth), %zu day + %zu night 360° queries, %zu crops in %.1f s (%s renderer)\n",
                s.scene.c_str(), o->out.c_str(), s.mapping, s.day, s.night, s.crops, s.seconds, s.renderer.c_str());
    const int status = job.Finish();
    std::printf("%s\n", job.summary().Line().c_str());
    if (!o->s.lidar.empty()) std::printf("vircam synth: %zu lidar scans (%s) -> %s/lidar\n", s.scans, o->s.lidar.c_str(), o->out.c_str());
    if (s.failures) std::fprintf(stderr, "vircam synth: %zu frames and crops failed\n", s.failures);
    return status;
  };
}

}  // namespace vircam::cli
