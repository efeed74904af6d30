// vircam vc1 / vc2: the paper's virtual-camera image sets (host/views/virtual_views.h, docs/cli.md).
#include <cstdio>
#include <memory>
#include <span>
#include <sstream>
#include <stdexcept>

#include "engine/core/camera_file.h"
#include "engine/gpu/context.h"
#include "host/io/atomic_file.h"
#include "host/dataset/loc360.h"
#include "host/jobs/job.h"
#include "host/views/virtual_views.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {
namespace {

struct Common {
  std::string scene, out, interp = "bilinear", ext = "jpg", device;
  std::vector<std::string> cameras;
  int quality = 95;
  StreamCli stream;
  JobCli job;
};

void AddCommon(CLI::App* cmd, Common& c, const char* cameras_help) {
  cmd->add_option("SCENE", c.scene, "the 360Loc scene folder")->required();
  cmd->add_option("--out", c.out, "the output folder")->required();
  AddListOption(cmd, "--cameras", c.cameras, cameras_help);
  AddInterpOption(cmd, c.interp, "default bilinear");
  AddImageExtOption(cmd, c.ext, "image extension: jpg (default), png, tif");
  cmd->add_option("--quality", c.quality, "JPEG quality 1..100 (default 95)")->check(CLI::Range(1, 100));
  c.stream.Add(cmd, "input images");
  c.job.Add(cmd, "input images");
  AddDeviceOption(cmd, c.device);
}

// Options -> ViewJobOptions; throws UsageError for bad values.
ViewJobOptions ViewOptions(const Common& c) {
  ViewJobOptions o;
  o.out = c.out;
  o.cameras = NonEmpty(c.cameras);
  o.interp = *InterpFromName(c.interp);
  o.extension = c.ext;
  o.jpeg_quality = c.quality;
  const JobOptions j = c.job.Make();
  o.force = j.force;
  o.shard = j.shard;
  c.stream.Apply(o.stream);
  return o;
}

template <class Render>
int RunJob(const char* name, const Common& c, Render&& render) {
  ViewJobOptions o = ViewOptions(c);
  const std::string label = std::string("vircam ") + name;
  ProgressPrinter progress(stderr, label);
  o.on_progress = [&](const StreamProgress& p) { progress.Update({p.frames_done, p.frames_total, p.seconds}); };
  o.on_failure = [&](const StreamFailure& f) {
    progress.Finish();
    std::fprintf(stderr, "%s: error: %s (%zu view%s)\n", label.c_str(), f.message().c_str(), f.tags.size(), f.tags.size() == 1 ? "" : "s");
  };
  const Loc360Scene scene = OpenLoc360Scene(c.scene);
  gpu::Context ctx(CommandContextOptions(c.device));
  // Options that do not fit the scene (an unknown camera) are usage errors.
  const ViewJobSummary sum = AsUsage([&] { return render(scene, o, ctx); });
  progress.Finish();
  std::printf("%s: %zu images read, %zu views written, %zu skipped, %zu failed (%zu errors) in %s (%.2f images/s) on %s\n",
              c.scene.c_str(), sum.inputs_read, sum.written, sum.skipped, sum.failed, sum.failures.size(),
              FormatDuration(sum.seconds).c_str(), sum.seconds > 0 ? sum.inputs_read / sum.seconds : 0.0, ctx.info().name.c_str());
  JobSummary job;
  job.command = name;
  job.input = c.scene;
  job.output = c.out;
  job.device = ctx.info().name;
  job.shard = o.shard;
  sum.Fill(job);
  if (!c.job.summary.empty()) WriteSummaryFile(c.job.summary, job.Json() + "\n");
  return job.exit_status();
}

}  // namespace

Runner AddVc1Command(CLI::App& app) {
  auto c = std::make_shared<Common>();
  auto to = std::make_shared<std::string>("equirect:2048x1024");
  CLI::App* cmd = app.add_subcommand("vc1", "VC1: paint every query_<camera> image back onto the sphere, with its mask");
  AddCommon(cmd, *c, "comma-separated query cameras, e.g. pinhole,fisheye2 (default: all found)");
  cmd->add_option("--to", *to, "the output camera, as in vircam remap (default equirect:2048x1024)");
  return [c, to]() -> int {
    Vc1Options vc1;
    try {
      vc1.sphere = ResolveCamera(*to, std::make_pair(2048, 1024));
    } catch (const std::exception& e) {
      throw UsageError(std::string("--to: ") + e.what());
    }
    return RunJob("vc1", *c, [&](const Loc360Scene& s, const ViewJobOptions& o, gpu::Context& ctx) { return RenderVc1(s, vc1, o, ctx); });
  };
}

Runner AddVc2Command(CLI::App& app) {
  auto c = std::make_shared<Common>();
  auto vc2 = std::make_shared<Vc2Options>();
  CLI::App* cmd = app.add_subcommand("vc2", "VC2: expand every mapping (reference) image into a cube map and virtual camera views");
  AddCommon(cmd, *c, "virtual cameras besides the cube map, e.g. fisheye2,pinhole (camera_config/ names or presets; default none)");
  cmd->add_option("--faces", vc2->cube_faces, "cube faces: 6, or 5 without the bottom face (default 6)")->check(CLI::IsMember({5, 6}));
  cmd->add_option("--face-size", vc2->cube_size, "cube face size in pixels (default 512)")->check(CLI::PositiveNumber);
  cmd->add_option("--yaws", vc2->yaws, "views per --cameras camera, at evenly spaced yaws (default 4)")->check(CLI::PositiveNumber);
  return [c, vc2]() -> int {
    return RunJob("vc2", *c, [&](const Loc360Scene& s, const ViewJobOptions& o, gpu::Context& ctx) { return RenderVc2(s, *vc2, o, ctx); });
  };
}

}  // namespace vircam::cli
