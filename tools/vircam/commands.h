#pragma once
// The vircam subcommands. Each Add*Command registers its options on the app and returns the
// function that runs it; main() runs the one that was chosen and maps exceptions to exit codes.
#include <functional>
#include <stdexcept>

#include <CLI/CLI.hpp>

namespace vircam::cli {

// Exit codes: 0 success, 1 something failed (the message says what), 2 bad command line,
// 3 Vulkan validation messages (VIRCAM_VALIDATION=1).
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
// Only with VIRCAM_VALIDATION=1: the Vulkan validation layer reported something (printed above),
// whatever the command's own result.
constexpr int kExitValidation = 3;

// A command line that is wrong in a way CLI11 cannot see (a bad --shard, options that do not go
// together): main() prints it and exits kExitUsage. Any other exception exits kExitFailure.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

using Runner = std::function<int()>;

Runner AddRemapCommand(CLI::App& app);
Runner AddCamerasCommand(CLI::App& app);
Runner AddDevicesCommand(CLI::App& app);
Runner AddDemoCommand(CLI::App& app);
Runner AddCropCommand(CLI::App& app);
Runner AddVc1Command(CLI::App& app);
Runner AddVc2Command(CLI::App& app);
Runner AddDepthCommand(CLI::App& app);
Runner AddRenderCommand(CLI::App& app);
Runner AddEvalCommand(CLI::App& app);
Runner AddLocalizeCommand(CLI::App& app);
Runner AddRetrieveCommand(CLI::App& app);
Runner AddSynthCommand(CLI::App& app);
Runner AddLidarCommand(CLI::App& app);
Runner AddRegisterCommand(CLI::App& app);
Runner AddFuseCommand(CLI::App& app);
Runner AddDepthErrorCommand(CLI::App& app);

}  // namespace vircam::cli
