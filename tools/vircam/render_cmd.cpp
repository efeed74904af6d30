// vircam render: shaded images (and depth) of a scene for a camera at many poses (docs/cli.md,
// docs/rendering.md). Pose and camera handling, resume and per-pose failures as vircam depth.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/core/bvh.h"
#include "engine/core/number_list.h"
#include "engine/core/camera_file.h"
#include "engine/core/scene_io.h"
#include "engine/gpu/context.h"
#include "engine/ops/render.h"
#include "host/dataset/pose.h"
#include "host/jobs/pose_jobs.h"
#include "host/io/image_io.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {
namespace {

namespace fs = std::filesystem;

// "a" or "a,b,c" (what: the option, for the message) -> n floats; a malformed list is a usage error.
std::vector<float> ParseFloats(const std::string& text, const std::string& what) {
  try {
    const std::vector<double> d = ParseNumberList(text, what);
    return std::vector<float>(d.begin(), d.end());
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(what, e.what());
  }
}
Eigen::Vector3f Colour(const std::string& text, const std::string& what) {
  const std::vector<float> v = ParseFloats(text, what);
  if (v.size() == 1) return Eigen::Vector3f::Constant(v[0]);
  if (v.size() == 3) return {v[0], v[1], v[2]};
  throw CLI::ValidationError(what, "\"" + text + "\" needs one value or three (R,G,B)");
}

}  // namespace

Runner AddRenderCommand(CLI::App& app) {
  struct Options {
    std::string scene, camera, out, kind = "range", device, ext = "png", tone = "filmic";
    PoseFileCli poses;
    std::string ambient = "0.3", background = "0", sun;
    bool depth = false, mask = false, force = false, no_shadows = false, no_scene_lights = false, no_mips = false,
         cpu = false;
    float exposure = 1.f;
    int batch = 4;
    JobCli job;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("render", "Shaded images (and depth) of a scene (glTF, PLY, OBJ) for a camera at every pose of a pose file");
  cmd->add_option("--scene", o->scene, "the scene: .gltf .glb (materials, textures, lights) or .ply .obj ... (white)")->required();
  cmd->add_option("--camera", o->camera, "camera: preset name, camera file, or equirect:WxH")->required();
  o->poses.Add(cmd, "pose file: 360Loc camera_pose.json / pose txt, or hloc", "360loc", true);
  cmd->add_option("--out", o->out, "output folder: <name>.png per pose (8-bit sRGB)")->required();
  AddImageExtOption(cmd, o->ext, "image extension: png (default), jpg, tif");
  cmd->add_flag("--depth", o->depth, "also <name>.exr: depth of the same rays (float32 metres, 0 = no hit, as vircam depth)");
  cmd->add_option("--kind", o->kind, "depth: range (default) or z")
      ->check(CLI::IsMember(EnumNames<DepthKind>(DepthKindName, DepthKindFromName)));
  cmd->add_flag("--mask", o->mask, "also <name>_mask.png: 255 where the ray hit the scene");
  cmd->add_option("--ambient", o->ambient, "ambient light: V or R,G,B (linear, default 0.3)");
  cmd->add_option("--exposure", o->exposure, "multiplies the radiance before the tone curve (default 1)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--tone", o->tone, "tone curve: filmic (default, ACES fit), reinhard, clamp")
      ->check(CLI::IsMember(EnumNames<ToneCurve>(ToneCurveName, ToneCurveFromName)));
  cmd->add_option("--sun", o->sun, "add a directional light: X,Y,Z[,INTENSITY] (world direction it shines along; default intensity 1)");
  cmd->add_flag("--no-scene-lights", o->no_scene_lights, "ignore the scene file's lights");
  cmd->add_flag("--no-shadows", o->no_shadows, "no shadow rays");
  cmd->add_flag("--no-mips", o->no_mips, "bilinear textures without mip-maps (aliases; for comparisons)");
  cmd->add_option("--background", o->background, "colour of pixels that see nothing: V or R,G,B in 0..1 (default 0)");
  cmd->add_option("--batch", o->batch, "poses per GPU submission (default 4)")->check(CLI::Range(1, 256));
  cmd->add_flag("--cpu", o->cpu, "render with the CPU reference instead of the GPU (slow; for checks)");
  o->job.Add(cmd, "poses");
  AddDeviceOption(cmd, o->device);
  // The lighting and output options, checked (CLI::ValidationError names the option).
  auto parse_options = [](const Options& o) {
    RenderOptions opt;
    opt.lighting.ambient = Colour(o.ambient, "--ambient");
    opt.lighting.exposure = o.exposure;
    opt.lighting.tone = *ToneCurveFromName(o.tone);
    opt.lighting.shadows = !o.no_shadows;
    opt.lighting.use_scene_lights = !o.no_scene_lights;
    if (!o.sun.empty()) {
      const std::vector<float> v = ParseFloats(o.sun, "--sun");
      if (v.size() != 3 && v.size() != 4) throw CLI::ValidationError("--sun", "needs X,Y,Z or X,Y,Z,INTENSITY");
      Light sun;
      sun.direction = Eigen::Vector3f(v[0], v[1], v[2]);
      if (!(sun.direction.norm() > 0)) throw CLI::ValidationError("--sun", "the direction must not be zero");
      sun.direction.normalize();
      sun.intensity = v.size() == 4 ? v[3] : 1.f;
      opt.lighting.extra_lights.push_back(sun);
    }
    opt.background = Colour(o.background, "--background");
    opt.mipmaps = !o.no_mips;
    opt.depth_kind = *DepthKindFromName(o.kind);
    opt.want_depth = o.depth;
    try {
      opt.Check();
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("render", e.what());
    }
    return opt;
  };
  return [o, parse_options]() -> int {
    Job job("render", o->job.Make(), "poses");
    // Malformed lighting options are usage errors (exit 2): main() maps CLI11's errors.
    const RenderOptions opt = parse_options(*o);
    const Camera camera = ResolveCamera(o->camera, std::make_pair(2048, 1024));
    std::vector<std::string> bad_poses;  // a pose whose numbers are wrong fails alone
    const PoseList poses = ReadPosesKeepingBad(o->poses.poses, o->poses.Format(), bad_poses);
    SceneFileStats ss;
    const Scene scene = ReadScene(o->scene, &ss);
    std::printf("%s: %zu vertices, %zu triangles, %zu materials, %zu textures, %zu lights", o->scene.c_str(), ss.vertices,
                ss.triangles, scene.materials.size(), scene.textures.size(), scene.lights.size());
    if (ss.degenerate_removed) std::printf(" (warning: %zu degenerate triangles removed)", ss.degenerate_removed);
    if (ss.skipped_primitives) std::printf(" (%zu point/line primitives skipped)", ss.skipped_primitives);
    std::printf("\n");
    const Bvh bvh = BuildBvh(scene.mesh);
    std::printf("bvh: %zu nodes, depth %d, built in %.2f s\n", bvh.nodes.size(), bvh.depth, bvh.build_seconds);

    const PoseJobs plan =
        PlanPoseJobs(job, poses, o->poses.poses, o->out, {"." + o->ext, o->depth ? ".exr" : "", o->mask ? "_mask.png" : ""}, bad_poses);
    auto write = [&](const PoseJob& p, const RenderResult& r) {
      const std::vector<fs::path>& f = p.outputs;  // image, depth, mask
      try {
        WriteImage(f[0], r.rgb);
        if (!f[1].empty()) WriteImage(f[1], r.depth);
        if (!f[2].empty()) WriteImage(f[2], r.mask);
        job.Written();
      } catch (const std::exception& ex) {
        job.Fail({f[0], std::string("pose \"") + p.pose->name + "\": " + ex.what()});
      }
    };
    job.summary().device = "the CPU reference";
    if (o->cpu) {
      ForEachBatch(plan.todo.size(), 1, [&](size_t i, size_t e) {
        write(plan.todo[i], RenderCpu(scene, bvh, {camera, plan.todo[i].pose->pose.cam_from_world()}, opt));
        job.Progress(e, plan.todo.size());
      });
    } else if (!plan.todo.empty()) {
      gpu::Context ctx(CommandContextOptions(o->device));
      job.summary().device = ctx.info().name;
      Renderer renderer(ctx);
      const Renderer::SceneData data = renderer.Upload(scene, bvh);
      ForEachBatch(plan.todo.size(), size_t(o->batch), [&](size_t b, size_t e) {
        std::vector<RenderJob> jobs;
        for (size_t i = b; i < e; ++i) jobs.push_back({camera, plan.todo[i].pose->pose.cam_from_world()});
        const std::vector<RenderResult> results = renderer.Run(data, jobs, opt);
        for (size_t i = b; i < e; ++i) write(plan.todo[i], results[i - b]);
        job.Progress(e, plan.todo.size());
      });
    }
    const int status = job.Finish();
    std::printf("%s\n", job.summary().Line().c_str());
    return status;
  };
}

}  // namespace vircam::cli
