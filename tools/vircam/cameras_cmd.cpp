// vircam cameras [NAME]: the camera presets (the 360Loc paper's Table 2), or one as yaml.
#include <cstdio>
#include <memory>

#include "engine/core/camera_file.h"
#include "tools/vircam/commands.h"

namespace vircam::cli {

Runner AddCamerasCommand(CLI::App& app) {
  auto name = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("cameras", "List the camera presets, or print one (or a camera file) as yaml");
  cmd->add_option("NAME", *name, "preset name or camera file");
  return [name]() -> int {
    if (!name->empty()) {
      std::fputs(CameraToYaml(ResolveCamera(*name)).c_str(), stdout);
      return kExitOk;
    }
    std::printf("%-10s %-16s %-11s %8s\n", "name", "model", "size", "fov");
    for (const std::string& n : CameraPresetNames()) {
      Camera c = *CameraPreset(n);
      std::string size = std::to_string(c.width()) + "x" + std::to_string(c.height());
      std::printf("%-10s %-16s %-11s %7.1f°\n", n.c_str(), std::string(c.model_name()).c_str(), size.c_str(),
                  c.field_of_view_deg());
    }
    return kExitOk;
  };
}

}  // namespace vircam::cli
