#pragma once
// The job layer (docs/architecture.md, docs/cli.md "Jobs"): what every subcommand that writes many
// outputs shares, so that each of them resumes, shards, reports and exits the same way.
//
//   plan     the run's items in one deterministic order (a pose, a 360° frame, a query sequence, a
//            report file), each with the outputs it writes; JobOutputPath names them and refuses a
//            name that leaves the output folder (an absolute name, `..`, a symlink out of it)
//   shard    `--shard I/N` keeps the items whose index is I modulo N (shard.h)
//   resume   an item whose outputs all exist is skipped unless `force`; temp files that a killed
//            run left beside this shard's outputs are removed first (host/io/atomic_file.h)
//   run      outputs are written atomically (temp + rename) by the caller, in batches
//            (ForEachBatch) so memory stays bounded; progress with rate and ETA (progress.h)
//   report   counts and failures (a failed item is reported with its file and the reason, the
//            others go on), `--summary FILE` in one JSON schema for every subcommand
//            (JobSummary::Json, docs/cli.md "Summary"), and the exit status: 0 when every item
//            was written or skipped, 1 when one failed.
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "host/jobs/progress.h"
#include "host/jobs/shard.h"

namespace vircam {

// "seq/00012.jpg" -> dir/seq/00012<suffix> (the name's extension replaced by the suffix). Throws
// std::runtime_error for a name that is empty, absolute or climbs out of `dir` with "..", and for
// one that goes through a symlink resolving outside `dir` (CheckInsideFolder).
std::filesystem::path JobOutputPath(const std::filesystem::path& dir, const std::string& name,
                                    const std::string& suffix);

// Throws std::runtime_error unless `path` lies inside `dir`: `path` relative to `dir` has no ".."
// and every part of it that exists already (a folder, a symlink) resolves inside dir's own
// resolved location.
void CheckInsideFolder(const std::filesystem::path& dir, const std::filesystem::path& path);

// The resume rule: an output counts as done when it exists, unless `force`. (Outputs are written
// atomically, so one that exists is whole.)
bool OutputDone(const std::filesystem::path& output, bool force);

// Removes the stale temps (host/io/atomic_file.h, RemoveStaleTemps) of every output of the folder
// `dir` itself (not below it): for the small files a job writes whole from every shard (pose
// files, camera files, an index), which no item owns. Returns the number removed; never throws.
size_t RemoveStaleTempsIn(const std::filesystem::path& dir);

struct JobOptions {
  bool force = false;   // write outputs that exist (default: skip them, so a rerun resumes)
  Shard shard;          // this run's part of the items
  std::filesystem::path summary;  // write the summary here ("-": stdout; empty: nowhere)
  std::FILE* log = nullptr;       // failures and progress are printed here (nullptr: nowhere)
};

// One work item: a name for messages and the outputs that together make it done.
struct JobItem {
  std::string name;
  std::vector<std::filesystem::path> outputs;
};

struct JobFailure {
  std::filesystem::path file;  // the file at fault: an input, or an output that could not be written
  std::string reason;
  size_t items = 1;            // outputs (crops, views, poses...) it made fail
  std::string message() const { return file.string() + ": " + reason; }
};

// The one summary of every writing subcommand (docs/cli.md, "Summary"). Counts are of the
// subcommand's unit (`unit`: "poses", "crops", "views", "frames", "queries", "files").
struct JobSummary {
  std::string command;        // "depth"
  std::string input;          // the scene, pose file ... the run read
  std::string output;         // the folder it wrote into
  std::string device;         // the Vulkan device ("" where none was used)
  std::string unit = "items";
  Shard shard;
  size_t items = 0;           // in this shard (skipped ones included)
  size_t written = 0, skipped = 0, failed = 0;
  size_t stale_temps_removed = 0;
  double seconds = 0;
  std::vector<JobFailure> failures;
  std::string details = "{}";  // a JSON object of what only this subcommand counts
  bool ok() const { return failed == 0 && failures.empty(); }
  int exit_status() const { return ok() ? 0 : 1; }
  std::string Json() const;  // the schema of docs/cli.md, "Summary"
  // "<input>: 3 poses: 2 written, 1 skipped, 0 failed in 1.2 s on <device>"
  std::string Line() const;
};

// A run of one subcommand: plans its items, counts its outcomes, writes its summary. The counting
// calls may come from any thread.
class Job {
 public:
  Job(std::string command, JobOptions options, std::string unit = "items");

  const JobOptions& options() const { return options_; }
  JobSummary& summary() { return summary_; }

  // The items of this shard that still need writing (indices into `items`, in order): counts the
  // rest as skipped and removes the stale temps beside every output of the shard.
  std::vector<size_t> Plan(const std::vector<JobItem>& items);
  // The pieces of Plan, for callers whose shard item (a 360° frame) writes several units (crops)
  // that resume one by one: whether an output counts as done, and the stale-temp clean-up.
  bool Done(const std::filesystem::path& output) const;
  void RemoveStaleTemps(const std::vector<std::filesystem::path>& outputs);
  void RemoveStaleTempsIn(const std::filesystem::path& dir);

  void Written(size_t n = 1);
  void Skipped(size_t n = 1);
  void Fail(JobFailure failure);  // counts failure.items failed, prints "vircam <cmd>: error: ..."
  void Progress(size_t done, size_t total);  // progress of this run, in `unit`

  // Ends the run: ends the progress line, sets the time, writes --summary and returns the exit
  // status (0 ok, 1 some item failed).
  int Finish();

 private:
  std::string command_;
  JobOptions options_;
  JobSummary summary_;
  std::mutex mutex_;
  ProgressPrinter progress_;
  double start_;
};

// Calls run(begin, end) for each batch of `batch` indices of 0 .. count-1, in order (the memory
// of a run is that of one batch).
void ForEachBatch(size_t count, size_t batch, const std::function<void(size_t begin, size_t end)>& run);

// Writes `text` to `file` ("-": stdout) atomically.
void WriteSummaryFile(const std::filesystem::path& file, const std::string& text);

}  // namespace vircam
