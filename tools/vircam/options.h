#pragma once
// The option groups that several subcommands share (docs/cli.md, "Common options"), so that each
// is spelled, described and checked once.
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "host/dataset/pose.h"
#include "host/jobs/job.h"

namespace vircam::cli {

// --force, --shard I/N, --summary FILE: every subcommand that writes many outputs (host/jobs).
struct JobCli {
  bool force = false;
  std::string shard = "0/1";
  std::string summary;
  // `what`: the items the shard counts ("poses", "360° frames", "query sequences" ...).
  void Add(CLI::App* cmd, const std::string& what);
  // The job options; log to stderr. Throws UsageError for a bad --shard.
  JobOptions Make() const;
};

// --device: the Vulkan device.
void AddDeviceOption(CLI::App* cmd, std::string& device);

// --format of a pose file: 360loc (json or txt by the file's extension, the two forms 360Loc
// ships), or any PoseFormatName.
PoseFormat PoseFormatFor(const std::string& name, const std::filesystem::path& poses);

}  // namespace vircam::cli
