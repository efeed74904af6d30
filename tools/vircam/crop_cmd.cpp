// vircam crop: a 360Loc scene's crop queries rendered from its 360° frames (docs/cli.md).
#include <cstdio>
#include <memory>
#include <span>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "engine/core/number_list.h"
#include "engine/gpu/context.h"
#include "host/views/crop.h"
#include "host/io/atomic_file.h"
#include "host/dataset/loc360.h"
#include "host/jobs/job.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {

Runner AddCropCommand(CLI::App& app) {
  struct Options {
    std::string scene, interp = "bilinear", device, ext = "jpg";
    std::vector<std::string> cameras;
    std::string out, pitch = "-30,30", roll = "-10,10", images, sequence = "daytime_360_0";
    int quality = 95, sample = 0;
    uint64_t seed = 0;
    bool so3 = false, fixed_rig = false;
    PoseFileCli poses;
    StreamCli stream;
    JobCli job;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "crop", "Render a 360Loc scene's query_<camera> crops from its query_360 frames (360Loc's process.py)");
  cmd->add_option("SCENE", o->scene, "the scene folder (camera_config/, query_360/, query_<camera>/)");
  AddListOption(cmd, "--cameras", o->cameras, "comma-separated cameras, e.g. pinhole,fisheye1 (default: all found)");
  AddInterpOption(cmd, o->interp, "default bilinear (360Loc's own crops)");
  cmd->add_option("--quality", o->quality, "JPEG quality 1..100 (default 95)")->check(CLI::Range(1, 100));
  AddImageExtOption(cmd, o->ext, "output extension: jpg (default, 360Loc's), png, tif");
  cmd->add_option("--sample", o->sample,
                  "instead of the shipped crop poses: N random crops per 360° frame per camera (needs --out)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "with --sample: the folder of the new scene (query_<camera>/, camera_config/)");
  cmd->add_option("--images", o->images, "with --sample, instead of SCENE: a folder of 360° images (the plain form)");
  o->poses.Add(cmd, "with --images: their pose file", "hloc", false);
  cmd->add_option("--sequence", o->sequence, "with --images: the sequence they form (default daytime_360_0)");
  cmd->add_option("--seed", o->seed, "with --sample: the random seed (default 0); the same seed gives the same bytes");
  cmd->add_option("--pitch", o->pitch, "with --sample: pitch range MIN,MAX in degrees (default -30,30)");
  cmd->add_option("--roll", o->roll, "with --sample: roll range MIN,MAX in degrees (default -10,10)");
  cmd->add_flag("--so3", o->so3, "with --sample: rotations uniform on SO(3) instead of yaw/pitch/roll ranges");
  cmd->add_flag("--fixed-rig", o->fixed_rig,
                "with --sample: the same N rotations for every frame of a camera (a fixed rig; one remap plan per view)");
  o->stream.Add(cmd, "360° frames");
  o->job.Add(cmd, "360° frames");
  AddDeviceOption(cmd, o->device);
  return [o]() -> int {
    CropOptions opt;
    opt.cameras = NonEmpty(o->cameras);
    opt.interp = *InterpFromName(o->interp);
    opt.jpeg_quality = o->quality;
    opt.extension = o->ext;
    const JobOptions jo = o->job.Make();
    AsUsage([&] {
      if (o->sample == 0 && (!o->out.empty() || o->so3 || o->fixed_rig || !o->images.empty()))
        throw std::invalid_argument("--out, --so3, --fixed-rig and --images go with --sample N");
      if (o->scene.empty() == o->images.empty()) throw std::invalid_argument("give either SCENE or --images (with --sample)");
      if (!o->images.empty()) {
        if (o->poses.poses.empty()) throw std::invalid_argument("--images needs --poses FILE");
        opt.sample.plain = PlainFrames{o->images, o->poses.poses, o->poses.Format(), o->sequence};
      }
      opt.sample.count = o->sample;
      opt.sample.out = o->out;
      opt.sample.seed = o->seed;
      opt.sample.fixed_rig = o->fixed_rig;
      if (o->so3) opt.sample.distribution.kind = RotationDistribution::Kind::SO3;
      auto range = [](const std::string& text, const char* what, double& lo, double& hi) {
        std::vector<double> v;
        try {
          v = ParseNumberList(text, what);
        } catch (const std::invalid_argument&) {
        }
        if (v.size() != 2 || text.empty() || text.back() == ',')
          throw std::invalid_argument(std::string(what) + " '" + text + "': expected MIN,MAX in degrees, e.g. -30,30");
        lo = v[0], hi = v[1];
      };
      range(o->pitch, "--pitch", opt.sample.distribution.pitch_min, opt.sample.distribution.pitch_max);
      range(o->roll, "--roll", opt.sample.distribution.roll_min, opt.sample.distribution.roll_max);
      if (o->sample > 0) opt.sample.distribution.Check();
    });
    opt.shard = jo.shard;
    opt.force = jo.force;
    o->stream.Apply(opt.stream);
    ProgressPrinter progress(stderr, "vircam crop");
    opt.on_progress = [&](const StreamProgress& p) { progress.Update({p.frames_done, p.frames_total, p.seconds}); };
    opt.on_failure = [&](const CropFailure& f) {
      progress.Finish();
      std::fprintf(stderr, "vircam crop: error: %s (%zu crop%s)\n", f.message().c_str(), f.crops, f.crops == 1 ? "" : "s");
    };
    opt.on_sequence = [&](const CropSequenceCounts& c) {
      progress.Finish();
      std::printf("%s/%s: %zu crops written, %zu skipped, %zu failed\n", c.group.c_str(), c.name.c_str(), c.written,
                  c.skipped, c.failed);
      std::fflush(stdout);
    };
    Loc360Scene scene;
    if (!o->scene.empty()) {
      scene = OpenLoc360Scene(o->scene);
    } else {
      scene.root = o->images;
      if (opt.cameras.empty()) throw UsageError("--images needs --cameras (presets, e.g. pinhole,fisheye2)");
    }
    gpu::Context ctx(CommandContextOptions(o->device));
    // An option that does not fit the scene (an unknown camera) is a usage error.
    const CropSummary sum = AsUsage([&] { return RenderQueryCrops(scene, opt, ctx); });
    progress.Finish();
    std::printf("%s: %zu sequences, %zu frames read, %zu crops written, %zu skipped, %zu failed (%zu errors) in %s "
                "(%.2f frames/s) on %s\n",
                (o->scene.empty() ? o->images : o->scene).c_str(), sum.sequences.size(), sum.frames_read, sum.written, sum.skipped, sum.failed,
                sum.failures.size(), FormatDuration(sum.seconds).c_str(), sum.seconds > 0 ? sum.frames_read / sum.seconds : 0.0,
                ctx.info().name.c_str());
    JobSummary job;
    job.command = "crop";
    job.input = o->scene.empty() ? o->images : o->scene;
    job.output = o->out.empty() ? job.input : o->out;
    job.device = ctx.info().name;
    job.shard = opt.shard;
    FillJobSummary(sum, job);
    if (!jo.summary.empty()) WriteSummaryFile(jo.summary, job.Json() + "\n");
    return job.exit_status();
  };
}

}  // namespace vircam::cli
