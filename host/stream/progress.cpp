#include "host/stream/progress.h"

#include <unistd.h>

#include <cmath>

namespace vircam {

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = std::lround(s);
  if (t < 60) std::snprintf(buf, sizeof buf, "%lds", t);
  else if (t < 3600) std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
  return buf;
}

ProgressPrinter::ProgressPrinter(std::FILE* out, std::string label, int tty, double log_interval_s)
    : out_(out), label_(std::move(label)), tty_(tty < 0 ? ::isatty(::fileno(out)) != 0 : tty != 0),
      log_interval_s_(log_interval_s) {}

void ProgressPrinter::Update(const StreamProgress& p) {
  const double rate = p.seconds > 0 ? double(p.frames_done) / p.seconds : 0;
  const double eta = rate > 0 ? double(p.frames_total - p.frames_done) / rate : -1;
  const bool last = p.frames_done == p.frames_total;
  if (tty_) {
    if (!last && p.seconds - last_print_s_ < 0.1) return;  // 10 redraws a second at most
    last_print_s_ = p.seconds;
    constexpr int kWidth = 24;
    const int filled = p.frames_total ? int(kWidth * p.frames_done / p.frames_total) : kWidth;
    std::string bar(size_t(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(out_, "\r%s [%s] %zu/%zu frames  %.2f frames/s  ETA %s\x1b[K", label_.c_str(), bar.c_str(),
                 p.frames_done, p.frames_total, rate, last ? "0s" : FormatDuration(eta).c_str());
    drawn_ = true;
  } else {
    const size_t decile = p.frames_total ? 10 * p.frames_done / p.frames_total : 10;
    if (!last && decile == last_decile_ && p.seconds - last_print_s_ < log_interval_s_) return;
    last_decile_ = decile;
    last_print_s_ = p.seconds;
    std::fprintf(out_, "%s: %zu/%zu frames (%d%%), %.2f frames/s, ETA %s\n", label_.c_str(), p.frames_done,
                 p.frames_total, p.frames_total ? int(100 * p.frames_done / p.frames_total) : 100, rate,
                 last ? "0s" : FormatDuration(eta).c_str());
  }
  std::fflush(out_);
}

void ProgressPrinter::Finish() {
  if (tty_ && drawn_) std::fputc('\n', out_);
  drawn_ = false;
  std::fflush(out_);
}

}  // namespace vircam
