#include "host/jobs/job.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>

#include "host/io/atomic_file.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Whether `p` (both lexically normal and absolute) is `dir` or below it.
bool Below(const fs::path& dir, const fs::path& p) {
  auto d = dir.begin(), q = p.begin();
  for (; d != dir.end(); ++d, ++q) {
    if (d->empty()) continue;  // a trailing separator
    if (q == p.end() || *d != *q) return false;
  }
  return true;
}

}  // namespace

void CheckInsideFolder(const fs::path& dir, const fs::path& path) {
  const fs::path rel = path.lexically_relative(dir);
  if (rel.empty() || path.is_absolute() != dir.is_absolute() || *rel.begin() == "..")
    throw std::runtime_error("\"" + path.string() + "\" is not inside the output folder " + dir.string());
  // A symlink on the way (an existing folder or the file itself) must not lead out of dir.
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) return;  // nothing of dir exists yet: nothing can lead out of it
  fs::path at = dir;
  for (const fs::path& part : rel) {
    at /= part;
    if (!fs::is_symlink(fs::symlink_status(at, ec))) {
      if (!fs::exists(fs::symlink_status(at, ec))) break;  // the rest is yet to be made
      continue;
    }
    const fs::path target = fs::weakly_canonical(at, ec);
    if (ec || !Below(root, target))
      throw std::runtime_error("\"" + path.string() + "\" leads out of the output folder " + dir.string() +
                               " through the symlink " + at.string());
  }
}

fs::path JobOutputPath(const fs::path& dir, const std::string& name, const std::string& suffix) {
  fs::path rel = fs::path(name).lexically_normal();
  if (name.empty() || rel.empty() || rel == "." || rel.is_absolute() || rel.has_root_path() || *rel.begin() == ".." ||
      rel.filename().empty() || rel.filename() == ".")
    throw std::runtime_error("name \"" + name + "\" is not a relative path inside the output folder");
  rel.replace_extension();
  const fs::path out = dir / (rel.string() + suffix);
  CheckInsideFolder(dir, out);
  return out;
}

size_t RemoveStaleTempsIn(const fs::path& dir) {
  // The outputs that temp files `.<name>.tmp.<pid>.<random><ext>` in dir are for; RemoveStaleTemps
  // then removes those whose writer is gone.
  std::vector<fs::path> outputs;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string f = it->path().filename().string();
    const size_t mark = f.find(".tmp.");
    if (f.size() > 1 && f[0] == '.' && mark != std::string::npos && mark > 1) outputs.push_back(dir / f.substr(1, mark - 1));
  }
  return outputs.empty() ? 0 : RemoveStaleTemps(outputs);
}

std::string JobSummary::Json() const {
  nlohmann::ordered_json j;
  j["schema"] = "vircam.job.v1";
  j["command"] = command;
  j["input"] = input;
  j["output"] = output;
  j["device"] = device;
  j["shard"] = shard.ToString();
  j["ok"] = ok();
  j["unit"] = unit;
  j["items"] = items;
  j["written"] = written;
  j["skipped"] = skipped;
  j["failed"] = failed;
  j["stale_temps_removed"] = stale_temps_removed;
  j["seconds"] = seconds;
  j["per_second"] = seconds > 0 ? double(written) / seconds : 0.0;
  j["failures"] = nlohmann::ordered_json::array();
  for (const JobFailure& f : failures)
    j["failures"].push_back({{"file", f.file.string()}, {"reason", f.reason}, {"items", f.items}});
  j["details"] = nlohmann::ordered_json::parse(details.empty() ? "{}" : details);
  return j.dump(2);
}

std::string JobSummary::Line() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f s", seconds);
  return input + ": " + std::to_string(items) + " " + unit + ": " + std::to_string(written) + " written, " +
         std::to_string(skipped) + " skipped, " + std::to_string(failed) + " failed in " + buf +
         (device.empty() ? "" : " on " + device);
}

Job::Job(std::string command, JobOptions options, std::string unit)
    : command_(std::move(command)), options_(std::move(options)),
      progress_(options_.log, "vircam " + command_, unit), start_(Now()) {
  summary_.command = command_;
  summary_.unit = std::move(unit);
  summary_.shard = options_.shard;
}

bool OutputDone(const fs::path& output, bool force) {
  std::error_code ec;
  return !force && fs::exists(output, ec);
}

bool Job::Done(const fs::path& output) const { return OutputDone(output, options_.force); }

void Job::RemoveStaleTemps(const std::vector<fs::path>& outputs) {
  const size_t n = vircam::RemoveStaleTemps(outputs);
  std::lock_guard lock(mutex_);
  summary_.stale_temps_removed += n;
}

void Job::RemoveStaleTempsIn(const fs::path& dir) {
  const size_t n = vircam::RemoveStaleTempsIn(dir);
  std::lock_guard lock(mutex_);
  summary_.stale_temps_removed += n;
}

std::vector<size_t> Job::Plan(const std::vector<JobItem>& items) {
  std::vector<size_t> todo;
  std::vector<fs::path> outputs;
  for (size_t i = 0; i < items.size(); ++i) {
    if (!options_.shard.Contains(i)) continue;
    const JobItem& item = items[i];
    outputs.insert(outputs.end(), item.outputs.begin(), item.outputs.end());
    summary_.items++;
    if (!item.outputs.empty() && std::all_of(item.outputs.begin(), item.outputs.end(), [&](const fs::path& f) { return Done(f); }))
      summary_.skipped++;
    else
      todo.push_back(i);
  }
  RemoveStaleTemps(outputs);
  return todo;
}

void Job::Written(size_t n) {
  std::lock_guard lock(mutex_);
  summary_.written += n;
}

void Job::Skipped(size_t n) {
  std::lock_guard lock(mutex_);
  summary_.skipped += n;
}

void Job::Fail(JobFailure f) {
  std::lock_guard lock(mutex_);
  summary_.failed += f.items;
  if (options_.log) {
    progress_.Finish();
    std::fprintf(options_.log, "vircam %s: error: %s\n", command_.c_str(), f.message().c_str());
    std::fflush(options_.log);
  }
  summary_.failures.push_back(std::move(f));
}

void Job::Progress(size_t done, size_t total) {
  std::lock_guard lock(mutex_);
  progress_.Update({done, total, Now() - start_});
}

int Job::Finish() {
  progress_.Finish();
  summary_.seconds = Now() - start_;
  if (!options_.summary.empty()) WriteSummaryFile(options_.summary, summary_.Json() + "\n");
  return summary_.exit_status();
}

void ForEachBatch(size_t count, size_t batch, const std::function<void(size_t, size_t)>& run) {
  batch = std::max<size_t>(batch, 1);
  for (size_t b = 0; b < count; b += batch) run(b, std::min(count, b + batch));
}

void WriteSummaryFile(const fs::path& file, const std::string& text) {
  if (file == "-") {
    std::fputs(text.c_str(), stdout);
    std::fflush(stdout);
  } else {
    WriteFileAtomic(file, std::as_bytes(std::span(text.data(), text.size())));
  }
}

}  // namespace vircam
