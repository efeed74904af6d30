// vircam crop: a 360Loc scene's crop queries rendered from its 360° frames (docs/cli.md).
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "engine/gpu/context.h"
#include "host/crop.h"
#include "host/dataset/loc360.h"
#include "tools/vircam/commands.h"

namespace vircam::cli {

Runner AddCropCommand(CLI::App& app) {
  struct Options {
    std::string scene, cameras, interp = "bilinear", device, ext = "jpg";
    int quality = 95;
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "crop", "Render a 360Loc scene's query_<camera> crops from its query_360 frames (360Loc's process.py)");
  cmd->add_option("SCENE", o->scene, "the scene folder (camera_config/, query_360/, query_<camera>/)")->required();
  cmd->add_option("--cameras", o->cameras, "comma-separated cameras, e.g. pinhole,fisheye1 (default: all found)");
  cmd->add_option("--interp", o->interp, "nearest | bilinear | bicubic")
      ->check(CLI::IsMember({"nearest", "bilinear", "bicubic"}));
  cmd->add_option("--quality", o->quality, "JPEG quality 1..100 (default 95)")->check(CLI::Range(1, 100));
  cmd->add_option("--ext", o->ext, "output extension: jpg (default, 360Loc's), png, tif")
      ->check(CLI::IsMember({"jpg", "jpeg", "png", "tif", "tiff"}));
  cmd->add_flag("--force", o->force, "re-render crops whose output exists (default: skip them, so a rerun resumes)");
  cmd->add_option("--device", o->device, "Vulkan device: index or name (default: env VIRCAM_DEVICE, else the first GPU)");
  return [o]() -> int {
    CropOptions opt;
    std::stringstream s(o->cameras);
    for (std::string c; std::getline(s, c, ',');)
      if (!c.empty()) opt.cameras.push_back(c);
    opt.interp = *InterpFromName(o->interp);
    opt.jpeg_quality = o->quality;
    opt.extension = o->ext;
    opt.force = o->force;
    opt.on_failure = [](const CropFailure& f) {
      std::fprintf(stderr, "vircam crop: error: %s (%zu crop%s)\n", f.message().c_str(), f.crops, f.crops == 1 ? "" : "s");
    };
    opt.on_sequence = [](const CropSequenceCounts& c) {
      std::printf("%s/%s: %zu crops written, %zu skipped, %zu failed\n", c.group.c_str(), c.name.c_str(), c.written,
                  c.skipped, c.failed);
      std::fflush(stdout);
    };
    const Loc360Scene scene = OpenLoc360Scene(o->scene);
    gpu::Context ctx({.device = o->device});
    CropSummary sum;
    try {
      sum = RenderQueryCrops(scene, opt, ctx);
    } catch (const std::invalid_argument& e) {  // an option that does not fit the scene: a usage error
      std::fprintf(stderr, "vircam crop: error: %s\n", e.what());
      return kExitUsage;
    }
    std::printf("%s: %zu sequences, %zu frames read, %zu crops written, %zu skipped, %zu failed (%zu errors) on %s\n",
                o->scene.c_str(), sum.sequences.size(), sum.frames_read, sum.written, sum.skipped, sum.failed,
                sum.failures.size(), ctx.info().name.c_str());
    return sum.ok() ? kExitOk : kExitFailure;
  };
}

}  // namespace vircam::cli
