#pragma once
// `vircam devices [--json]`: lists the Vulkan devices vircam can see, with the limits that matter
// to it.
#include <functional>

namespace CLI {
class App;
}

namespace vircam::cli {

// Prints a table (or, with `json`, a JSON array) of ListDevices() to stdout. Returns the process
// exit code: 0, or 1 (with the reason on stderr) if Vulkan cannot be used at all.
int RunDevicesCommand(bool json);

// Registers the `devices` subcommand on `app` and returns what runs it (see commands.h).
std::function<int()> AddDevicesCommand(CLI::App& app);

}  // namespace vircam::cli
