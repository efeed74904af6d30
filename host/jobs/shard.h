#pragma once
// Shards for job arrays (docs/cli.md, "Shards"): `--shard I/N` takes the work items whose index in
// the run's full, deterministic item order is I modulo N (I = 0 .. N-1, the numbering of Slurm's
// SLURM_ARRAY_TASK_ID from 0 and Kubernetes' JOB_COMPLETION_INDEX). The order is fixed by the
// dataset and the options, not by what is already done, so a shard is the same set of items on a
// resumed run, and the N shards together are exactly the items of a single run.
#include <cstddef>
#include <string>
#include <string_view>

namespace vircam {

struct Shard {
  size_t index = 0;
  size_t count = 1;

  bool Contains(size_t item) const { return item % count == index; }
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
  // "I/N" with 0 <= I < N; throws std::invalid_argument saying what is wrong.
  static Shard Parse(std::string_view text);
};

}  // namespace vircam
