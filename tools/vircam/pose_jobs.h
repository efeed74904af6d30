#pragma once
// What `vircam depth` and `vircam render` share: a pose file read by its --format, an output path
// per pose and kind of output, resume (a pose whose outputs all exist is skipped), batches of poses
// per GPU submission with progress, and the closing summary line.
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "host/dataset/pose.h"

namespace vircam::cli {

// --format: 360loc (json or txt by the file's extension, the two forms 360Loc ships), or any
// PoseFormatName.
PoseFormat PoseFormatFor(const std::string& name, const std::filesystem::path& poses);

// "seq/00012.jpg" -> DIR/seq/00012<suffix>. Names that would leave DIR are refused
// (std::runtime_error).
std::filesystem::path PoseOutputPath(const std::filesystem::path& dir, const std::string& name,
                                     const std::string& suffix);

struct PoseJob {
  const NamedPose* pose = nullptr;
  std::vector<std::filesystem::path> outputs;  // one per suffix; empty where the suffix was ""
};

struct PoseJobPlan {
  std::vector<PoseJob> todo;
  size_t skipped = 0;  // every output exists (and not --force)
  size_t failed = 0;   // the pose's name gives no output path (reported on stderr)
};

// One job per pose that still needs rendering: outputs DIR/<name without extension><suffix> for each
// non-empty suffix. `command` ("vircam depth") and `poses_file` name the messages.
PoseJobPlan PlanPoseJobs(const PoseList& poses, const std::filesystem::path& dir,
                         const std::vector<std::string>& suffixes, bool force, const std::string& command,
                         const std::string& poses_file);

// Calls run(begin, end) for each batch of `batch` jobs and prints "<end>/<count> poses" after each.
void ForEachBatch(size_t count, size_t batch, const std::function<void(size_t begin, size_t end)>& run);

// Counts of a run, and the closing line: "<poses file>: N poses: W written, S skipped, F failed in
// T s on <device>".
struct PoseRunCounts {
  size_t written = 0, skipped = 0, failed = 0;
};
void PrintPoseRunSummary(const std::string& poses_file, size_t poses, const PoseRunCounts& counts, double seconds,
                         const std::string& device);

}  // namespace vircam::cli
