#pragma once
// The option groups and value parsers that several subcommands share (docs/cli.md, "Common
// options"), so that each option is spelled, described and checked once:
//   JobCli      --force --shard --summary    every command that writes many outputs (host/jobs)
//   StreamCli   --memory --threads --batch   the streaming commands (crop, vc1, vc2)
//   PoseFileCli --poses --format             a pose file and its format
//   AddDeviceOption, AddImageExtOption, AddListOption, AddInterpOption
// Enum choices come from the enums' own name functions (EnumNames), never from a list written
// out again. Errors: a value CLI11 cannot check is a UsageError (commands.h, exit 2).
#include <filesystem>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <CLI/CLI.hpp>

#include "engine/gpu/context.h"
#include "host/dataset/pose.h"
#include "host/jobs/job.h"
#include "host/stream/frame_pipeline.h"
#include "tools/vircam/commands.h"

namespace vircam::cli {

// The names of an enum's values 0, 1, 2, ... for as long as from_name(name(value)) gives the value
// back (from_name may return the enum, an optional of it, or throw for an unknown name).
template <class E, class NameFn, class FromNameFn>
std::vector<std::string> EnumNames(NameFn name, FromNameFn from_name) {
  std::vector<std::string> out;
  for (int i = 0; i < 256; ++i) {
    const E e = static_cast<E>(i);
    const std::string n(name(e));
    bool back = false;
    try {
      const auto r = from_name(n);
      if constexpr (std::is_same_v<std::decay_t<decltype(r)>, E>) back = r == e;
      else back = r && *r == e;
    } catch (const std::exception&) {
    }
    if (!back) break;
    out.push_back(n);
  }
  return out;
}

// "a|b|c", for help texts.
std::string JoinNames(const std::vector<std::string>& names, const std::string& separator = " | ");

// Runs f; an std::invalid_argument from it (an options struct's Check) becomes a UsageError.
template <class F>
decltype(auto) AsUsage(F&& f) {
  try {
    return f();
  } catch (const UsageError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

// --force, --shard I/N, --summary FILE.
struct JobCli {
  bool force = false;
  std::string shard = "0/1";
  std::string summary;
  // `what`: the items the shard counts ("poses", "360° frames", "query sequences" ...).
  void Add(CLI::App* cmd, const std::string& what);
  // The job options; log to stderr. Throws UsageError for a bad --shard.
  JobOptions Make() const;
};

// --memory, --threads, --batch of a streaming command.
struct StreamCli {
  std::string memory, plan_cache;
  int threads = 0;
  int batch = 8;
  // `what`: what a submission batches ("360° frames", "input images").
  void Add(CLI::App* cmd, const std::string& what);
  // Sets the memory budget, threads and batch; throws UsageError for a bad --memory.
  void Apply(StreamOptions& stream) const;
};

// --poses FILE and --format (360loc: json or txt by the file's extension, or any PoseFormatName).
struct PoseFileCli {
  std::string poses;
  std::string format;
  // `required`: --poses must be given. `format` is the default format.
  void Add(CLI::App* cmd, const std::string& poses_help, const std::string& format, bool required);
  PoseFormat Format() const;
};
// The --format values: "360loc" and every PoseFormatName.
std::vector<std::string> PoseFormatChoices();
PoseFormat PoseFormatFor(const std::string& name, const std::filesystem::path& poses);

// --device: the Vulkan device.
void AddDeviceOption(CLI::App* cmd, std::string& device);

// What every command's Vulkan context is made with: `device` (--device; "" is VIRCAM_DEVICE, else
// the default) and, where the environment has VIRCAM_VALIDATION=1, the Khronos validation layer,
// each message printed to stderr ("vircam: Vulkan validation: [error] VUID-...") and counted.
// Throws, as gpu::Context does, if validation is asked for and the layer is not installed.
gpu::ContextOptions CommandContextOptions(const std::string& device);
// The validation messages printed so far; main() exits kExitValidation when there are any.
size_t ValidationMessageCount();

// --ext: an output image format, by its extension (jpg, jpeg, png, tif, tiff).
void AddImageExtOption(CLI::App* cmd, std::string& ext, const std::string& help);

// --interp: every InterpName.
void AddInterpOption(CLI::App* cmd, std::string& interp, const std::string& help);

// A comma-separated list (CLI11's delimiter; the option may also be repeated). Empty items are
// dropped where it is used (NonEmpty), so `--cameras ''` is the empty list.
CLI::Option* AddListOption(CLI::App* cmd, const std::string& name, std::vector<std::string>& values,
                           const std::string& help);
std::vector<std::string> NonEmpty(const std::vector<std::string>& values);

}  // namespace vircam::cli
