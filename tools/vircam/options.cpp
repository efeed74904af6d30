#include "tools/vircam/options.h"

#include <cstdio>

#include "tools/vircam/commands.h"

namespace vircam::cli {

namespace fs = std::filesystem;

void JobCli::Add(CLI::App* cmd, const std::string& what) {
  cmd->add_flag("--force", force, "rewrite outputs that exist (default: skip them, so a rerun resumes)");
  cmd->add_option("--shard", shard, "I/N: only the " + what + " whose index is I modulo N (0 <= I < N), for job arrays");
  cmd->add_option("--summary", summary, "write a JSON summary of the run to this file (- for stdout; docs/cli.md, Summary)");
}

JobOptions JobCli::Make() const {
  JobOptions o;
  o.force = force;
  try {
    o.shard = Shard::Parse(shard);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--shard: ") + e.what());
  }
  o.summary = summary;
  o.log = stderr;
  return o;
}

void AddDeviceOption(CLI::App* cmd, std::string& device) {
  cmd->add_option("--device", device, "Vulkan device: index or name (default: env VIRCAM_DEVICE, else the first GPU)");
}

PoseFormat PoseFormatFor(const std::string& name, const fs::path& poses) {
  if (name == "360loc") return poses.extension() == ".json" ? PoseFormat::Loc360Json : PoseFormat::Loc360Txt;
  return PoseFormatFromName(name);
}

}  // namespace vircam::cli
