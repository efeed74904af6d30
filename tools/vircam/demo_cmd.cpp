// vircam demo: the panorama shipped in assets/ seen by the paper's five cameras (Table 2), plus a
// contact sheet. What README's first command runs.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "engine/core/camera_file.h"
#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "host/contact_sheet.h"
#include "host/image_io.h"
#include "tools/vircam/commands.h"

namespace vircam::cli {

Runner AddDemoCommand(CLI::App& app) {
  struct Options {
    std::string input = VIRCAM_ASSETS_DIR "/panoramas/apollo17_equirect.png";
    std::string out = "demo_out";
    std::string device;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("demo", "Remap a panorama into the five 360Loc cameras and write a contact sheet");
  cmd->add_option("--input", o->input, "equirect panorama")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder")->capture_default_str();
  cmd->add_option("--device", o->device, "Vulkan device: index or name");
  return [o]() -> int {
    namespace fs = std::filesystem;
    Image pano = ReadImage(o->input);
    Camera pano_cam = Camera::Equirect(pano.width, pano.height);
    gpu::Context ctx({.device = o->device});
    std::printf("device: %s\n", ctx.info().name.c_str());
    Remapper remapper(ctx);
    Remapper::Input in{&pano, pano_cam};
    std::vector<Remapper::Job> jobs;
    const std::vector<std::string> names = CameraPresetNames();
    for (const std::string& n : names) jobs.push_back({0, {*CameraPreset(n), Mat3::Identity(), Interp::Bilinear}, false});
    auto results = remapper.Run({&in, 1}, jobs);  // all five in one submission
    std::vector<const Image*> tiles;
    for (size_t i = 0; i < names.size(); ++i) {
      fs::path p = fs::path(o->out) / (names[i] + ".png");
      WriteImage(p, results[i].image);
      std::printf("  %-9s %s  %s\n", names[i].c_str(), p.c_str(), jobs[i].output.camera.Describe().c_str());
      tiles.push_back(&results[i].image);
    }
    fs::path sheet = fs::path(o->out) / "contact_sheet.png";
    WriteImage(sheet, MakeContactSheet(tiles, 256));
    std::printf("contact sheet: %s\n", sheet.c_str());
    return kExitOk;
  };
}

}  // namespace vircam::cli
