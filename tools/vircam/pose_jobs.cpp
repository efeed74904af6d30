#include "tools/vircam/pose_jobs.h"

#include <algorithm>
#include <exception>
#include <stdexcept>

namespace vircam::cli {

namespace fs = std::filesystem;

PoseFormat PoseFormatFor(const std::string& name, const fs::path& poses) {
  if (name == "360loc") return poses.extension() == ".json" ? PoseFormat::Loc360Json : PoseFormat::Loc360Txt;
  return PoseFormatFromName(name);
}

fs::path PoseOutputPath(const fs::path& dir, const std::string& name, const std::string& suffix) {
  fs::path rel = fs::path(name).lexically_normal();
  if (rel.empty() || rel.is_absolute() || *rel.begin() == "..")
    throw std::runtime_error("pose name \"" + name + "\" is not a relative path inside the output folder");
  rel.replace_extension();
  return dir / (rel.string() + suffix);
}

PoseJobPlan PlanPoseJobs(const PoseList& poses, const fs::path& dir, const std::vector<std::string>& suffixes,
                         bool force, const std::string& command, const std::string& poses_file) {
  PoseJobPlan plan;
  for (const NamedPose& p : poses) {
    PoseJob job{&p, {}};
    try {
      for (const std::string& s : suffixes) job.outputs.push_back(s.empty() ? fs::path() : PoseOutputPath(dir, p.name, s));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: error: %s: %s\n", command.c_str(), poses_file.c_str(), e.what());
      ++plan.failed;
      continue;
    }
    const bool done = !force && std::all_of(job.outputs.begin(), job.outputs.end(),
                                            [](const fs::path& f) { return f.empty() || fs::exists(f); });
    if (done) {
      ++plan.skipped;
      continue;
    }
    plan.todo.push_back(std::move(job));
  }
  return plan;
}

void ForEachBatch(size_t count, size_t batch, const std::function<void(size_t, size_t)>& run) {
  batch = std::max<size_t>(batch, 1);
  for (size_t b = 0; b < count; b += batch) {
    const size_t e = std::min(count, b + batch);
    run(b, e);
    std::printf("%zu/%zu poses\n", e, count);
    std::fflush(stdout);
  }
}

void PrintPoseRunSummary(const std::string& poses_file, size_t poses, const PoseRunCounts& c, double seconds,
                         const std::string& device) {
  std::printf("%s: %zu poses: %zu written, %zu skipped, %zu failed in %.1f s on %s\n", poses_file.c_str(), poses,
              c.written, c.skipped, c.failed, seconds, device.c_str());
}

}  // namespace vircam::cli
