#include "host/jobs/pose_jobs.h"

#include <exception>

namespace vircam {

PoseJobs PlanPoseJobs(Job& job, const PoseList& poses, const std::string& poses_file, const std::filesystem::path& dir,
                      const std::vector<std::string>& suffixes, const std::vector<std::string>& bad_poses) {
  job.summary().input = poses_file;
  job.summary().output = dir.string();
  std::vector<JobItem> items(poses.size());
  std::vector<std::string> bad(poses.size());  // why the pose gives no output
  for (size_t i = 0; i < poses.size(); ++i) {
    items[i].name = poses[i].name;
    if (i < bad_poses.size() && !bad_poses[i].empty()) {
      bad[i] = bad_poses[i];  // no outputs: it fails on every run, never counts as done
      continue;
    }
    try {
      for (const std::string& s : suffixes)
        if (!s.empty()) items[i].outputs.push_back(JobOutputPath(dir, poses[i].name, s));
    } catch (const std::exception& e) {
      bad[i] = e.what();
      items[i].outputs.clear();
    }
  }
  PoseJobs plan;
  for (size_t i : job.Plan(items)) {
    if (!bad[i].empty()) {
      job.Fail({poses_file, bad[i]});
      continue;
    }
    PoseJob p{&poses[i], {}};
    size_t k = 0;
    for (const std::string& s : suffixes) p.outputs.push_back(s.empty() ? std::filesystem::path() : items[i].outputs[k++]);
    plan.todo.push_back(std::move(p));
  }
  return plan;
}

}  // namespace vircam
