// vircam crop: a 360Loc scene's crop queries rendered from its 360° frames (docs/cli.md).
#include <cstdio>
#include <memory>
#include <span>
#include <sstream>
#include <stdexcept>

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
    std::string scene, cameras, interp = "bilinear", device, ext = "jpg", memory;
    std::string out, pitch = "-30,30", roll = "-10,10", images, poses, format = "hloc", sequence = "daytime_360_0";
    int quality = 95, threads = 0, batch = 8, sample = 0;
    uint64_t seed = 0;
    bool so3 = false;
    JobCli job;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "crop", "Render a 360Loc scene's query_<camera> crops from its query_360 frames (360Loc's process.py)");
  cmd->add_option("SCENE", o->scene, "the scene folder (camera_config/, query_360/, query_<camera>/)");
  cmd->add_option("--cameras", o->cameras, "comma-separated cameras, e.g. pinhole,fisheye1 (default: all found)");
  cmd->add_option("--interp", o->interp,
                  "nearest | bilinear | bicubic | lanczos3 | aa (default bilinear: 360Loc's own crops)")
      ->check(CLI::IsMember([] {
        auto names = InterpNames();
        return std::vector<std::string>(names.begin(), names.end());
      }()));
  cmd->add_option("--quality", o->quality, "JPEG quality 1..100 (default 95)")->check(CLI::Range(1, 100));
  cmd->add_option("--ext", o->ext, "output extension: jpg (default, 360Loc's), png, tif")
      ->check(CLI::IsMember({"jpg", "jpeg", "png", "tif", "tiff"}));
  cmd->add_option("--sample", o->sample,
                  "instead of the shipped crop poses: N random crops per 360° frame per camera (needs --out)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "with --sample: the folder of the new scene (query_<camera>/, camera_config/)");
  cmd->add_option("--images", o->images, "with --sample, instead of SCENE: a folder of 360° images (the plain form)");
  cmd->add_option("--poses", o->poses, "with --images: their pose file");
  cmd->add_option("--format", o->format, "with --images: the pose file's format: hloc (default), 360loc-json, 360loc-txt");
  cmd->add_option("--sequence", o->sequence, "with --images: the sequence they form (default daytime_360_0)");
  cmd->add_option("--seed", o->seed, "with --sample: the random seed (default 0); the same seed gives the same bytes");
  cmd->add_option("--pitch", o->pitch, "with --sample: pitch range MIN,MAX in degrees (default -30,30)");
  cmd->add_option("--roll", o->roll, "with --sample: roll range MIN,MAX in degrees (default -10,10)");
  cmd->add_flag("--so3", o->so3, "with --sample: rotations uniform on SO(3) instead of yaw/pitch/roll ranges");
  cmd->add_option("--memory", o->memory, "memory for frames and crops in flight, e.g. 2G or 512M (default: a quarter of RAM, at most 8G)");
  cmd->add_option("--threads", o->threads, "decode and encode threads each (default: one per hardware thread)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--batch", o->batch, "360° frames per GPU submission (default 8)")->check(CLI::PositiveNumber);
  o->job.Add(cmd, "360° frames");
  AddDeviceOption(cmd, o->device);
  return [o]() -> int {
    CropOptions opt;
    std::stringstream s(o->cameras);
    for (std::string c; std::getline(s, c, ',');)
      if (!c.empty()) opt.cameras.push_back(c);
    opt.interp = *InterpFromName(o->interp);
    opt.jpeg_quality = o->quality;
    opt.extension = o->ext;
    JobOptions jo;
    try {
      jo = o->job.Make();
      if (o->sample == 0 && (!o->out.empty() || o->so3 || !o->images.empty()))
        throw std::invalid_argument("--out, --so3 and --images go with --sample N");
      if (o->scene.empty() == o->images.empty()) throw std::invalid_argument("give either SCENE or --images (with --sample)");
      if (!o->images.empty()) {
        if (o->poses.empty()) throw std::invalid_argument("--images needs --poses FILE");
        opt.sample.plain = PlainFrames{o->images, o->poses, PoseFormatFromName(o->format), o->sequence};
      }
      opt.sample.count = o->sample;
      opt.sample.out = o->out;
      opt.sample.seed = o->seed;
      if (o->so3) opt.sample.distribution.kind = RotationDistribution::Kind::SO3;
      auto range = [](const std::string& text, const char* what, double& lo, double& hi) {
        const size_t comma = text.find(',');
        size_t a = 0, b = 0;
        try {
          if (comma == std::string::npos) throw std::invalid_argument("");
          lo = std::stod(text.substr(0, comma), &a);
          hi = std::stod(text.substr(comma + 1), &b);
        } catch (const std::exception&) {
          a = 0;
        }
        if (comma == std::string::npos || a != comma || b != text.size() - comma - 1)
          throw std::invalid_argument(std::string(what) + " '" + text + "': expected MIN,MAX in degrees, e.g. -30,30");
      };
      range(o->pitch, "--pitch", opt.sample.distribution.pitch_min, opt.sample.distribution.pitch_max);
      range(o->roll, "--roll", opt.sample.distribution.roll_min, opt.sample.distribution.roll_max);
      if (o->sample > 0) opt.sample.distribution.Check();
      opt.shard = jo.shard;
      opt.force = jo.force;
      if (!o->memory.empty()) opt.stream.memory_budget = ParseByteSize(o->memory);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "vircam crop: error: %s\n", e.what());
      return kExitUsage;
    }
    opt.stream.decode_threads = opt.stream.encode_threads = o->threads;
    opt.stream.max_frames_per_submit = size_t(o->batch);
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
      if (opt.cameras.empty()) {
        std::fprintf(stderr, "vircam crop: error: --images needs --cameras (presets, e.g. pinhole,fisheye2)\n");
        return kExitUsage;
      }
    }
    gpu::Context ctx({.device = o->device});
    CropSummary sum;
    try {
      sum = RenderQueryCrops(scene, opt, ctx);
    } catch (const std::invalid_argument& e) {  // an option that does not fit the scene: a usage error
      std::fprintf(stderr, "vircam crop: error: %s\n", e.what());
      return kExitUsage;
    }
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
