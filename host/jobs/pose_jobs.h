#pragma once
// Jobs of one item per pose (`vircam depth`, `vircam render`): the pose's outputs are
// DIR/<pose name without its extension><suffix> for each kind of output (host/jobs/job.h names
// them and refuses names that leave DIR).
#include <filesystem>
#include <string>
#include <vector>

#include "host/dataset/pose.h"
#include "host/jobs/job.h"

namespace vircam {

struct PoseJob {
  const NamedPose* pose = nullptr;
  std::vector<std::filesystem::path> outputs;  // one per suffix; empty where the suffix was ""
};

struct PoseJobs {
  std::vector<PoseJob> todo;  // this shard's poses that still need writing, in pose-file order
};

// Plans `job` over `poses` (sets its summary's input to `poses_file` and output to `dir`); a pose
// whose name gives no output path, or that `bad_poses` (ReadPosesKeepingBad's) gives a reason for,
// is a failure of the job (its shard's), the rest go on.
PoseJobs PlanPoseJobs(Job& job, const PoseList& poses, const std::string& poses_file, const std::filesystem::path& dir,
                      const std::vector<std::string>& suffixes, const std::vector<std::string>& bad_poses = {});

}  // namespace vircam
