// vircam: the command line. See docs/cli.md.
// The one place that maps errors to exit codes: CLI11's parse errors and a command's UsageError or
// CLI::Error are usage errors (2); any other exception is a data error (1); a command's own return
// value (0, or 1 when an item of its job failed) otherwise; with VIRCAM_VALIDATION=1, any Vulkan
// validation message makes it 3.
#include <cstdio>
#include <exception>
#include <map>

#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

int main(int argc, char** argv) {
  using namespace vircam::cli;
  CLI::App app{"vircam: virtual cameras for omnidirectional visual localization (Vulkan compute)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vircam 0.1.0");
  std::map<const CLI::App*, Runner> runners;
  auto add = [&](Runner (*f)(CLI::App&)) {
    size_t before = app.get_subcommands({}).size();
    Runner r = f(app);
    runners[app.get_subcommands({})[before]] = std::move(r);
  };
  add(AddRemapCommand);
  add(AddCamerasCommand);
  add(AddDevicesCommand);
  add(AddDemoCommand);
  add(AddCropCommand);
  add(AddVc1Command);
  add(AddVc2Command);
  add(AddDepthCommand);
  add(AddRenderCommand);
  add(AddEvalCommand);
  add(AddLocalizeCommand);
  add(AddRetrieveCommand);
  add(AddSynthCommand);
  add(AddLidarCommand);
  add(AddRegisterCommand);
  add(AddFuseCommand);
  add(AddDepthErrorCommand);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  for (const CLI::App* sub : app.get_subcommands()) {
    int code = kExitUsage;
    try {
      code = runners.at(sub)();
    } catch (const UsageError& e) {
      std::fprintf(stderr, "vircam %s: error: %s\n", sub->get_name().c_str(), e.what());
      code = kExitUsage;
    } catch (const CLI::Error& e) {  // a value a command checks itself (CLI::ValidationError)
      std::fprintf(stderr, "vircam %s: error: %s\n", sub->get_name().c_str(), e.what());
      code = kExitUsage;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vircam %s: error: %s\n", sub->get_name().c_str(), e.what());
      code = kExitFailure;
    }
    // Counted up to here: the command's Vulkan context (and its leak report) is gone by now.
    if (const size_t n = ValidationMessageCount(); n > 0) {
      std::fprintf(stderr, "vircam %s: error: %zu Vulkan validation message(s) above (VIRCAM_VALIDATION=1)\n",
                   sub->get_name().c_str(), n);
      return kExitValidation;
    }
    return code;
  }
  return kExitUsage;
}
