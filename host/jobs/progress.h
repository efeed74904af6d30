#pragma once
// Progress of a long run, for people: on a terminal a bar redrawn in place,
//   vircam crop [#########...........]  412/1000 frames  3.40 frames/s  ETA 2m53s
// and otherwise (a log file, CI, a job array's output) a plain line for the first unit, then every
// 10 % of them or every `log_interval_s` seconds, whichever comes first:
//   vircam crop: 412/1000 frames (41%), 3.40 frames/s, ETA 2m53s
// The rate is over the whole run so far (units done / seconds), which is steady enough for an
// ETA once a few are done; units skipped as already done are not counted in it.
#include <cstddef>
#include <cstdio>
#include <string>

namespace vircam {

// "2m53s", "1h02m", "45s"; "?" for a negative or non-finite value.
std::string FormatDuration(double seconds);

struct ProgressState {
  size_t done = 0, total = 0;
  double seconds = 0;  // since the run started
};

class ProgressPrinter {
 public:
  // `out` nullptr: prints nothing. `unit`: what is counted ("frames", "poses"). `tty`: draw the
  // bar (default: whether `out` is a terminal).
  ProgressPrinter(std::FILE* out, std::string label, std::string unit = "frames", int tty = -1,
                  double log_interval_s = 30);
  void Update(const ProgressState& p);
  void Finish();  // ends the bar's line; prints nothing when no update was printed

 private:
  std::FILE* out_;
  std::string label_, unit_;
  bool tty_;
  double log_interval_s_;
  double last_print_s_ = -1e9;
  size_t last_decile_ = 0;
  bool drawn_ = false;
};

}  // namespace vircam
