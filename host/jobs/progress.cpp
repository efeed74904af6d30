#include "host/jobs/progress.h"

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

ProgressPrinter::ProgressPrinter(std::FILE* out, std::string label, std::string unit, int tty, double log_interval_s)
    : out_(out), label_(std::move(label)), unit_(std::move(unit)),
      tty_(out != nullptr && (tty < 0 ? ::isatty(::fileno(out)) != 0 : tty != 0)), log_interval_s_(log_interval_s) {}

void ProgressPrinter::Update(const ProgressState& p) {
  if (out_ == nullptr) return;
  const double rate = p.seconds > 0 ? double(p.done) / p.seconds : 0;
  const double eta = rate > 0 ? double(p.total - p.done) / rate : -1;
  const bool last = p.done == p.total;
  const char* unit = unit_.c_str();
  if (tty_) {
    if (!last && p.seconds - last_print_s_ < 0.1) return;  // 10 redraws a second at most
    last_print_s_ = p.seconds;
    constexpr int kWidth = 24;
    const int filled = p.total ? int(kWidth * p.done / p.total) : kWidth;
    std::string bar(size_t(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(out_, "\r%s [%s] %zu/%zu %s  %.2f %s/s  ETA %s\x1b[K", label_.c_str(), bar.c_str(), p.done, p.total,
                 unit, rate, unit, last ? "0s" : FormatDuration(eta).c_str());
    drawn_ = true;
  } else {
    const size_t decile = p.total ? 10 * p.done / p.total : 10;
    if (!last && decile == last_decile_ && p.seconds - last_print_s_ < log_interval_s_) return;
    last_decile_ = decile;
    last_print_s_ = p.seconds;
    std::fprintf(out_, "%s: %zu/%zu %s (%d%%), %.2f %s/s, ETA %s\n", label_.c_str(), p.done, p.total, unit,
                 p.total ? int(100 * p.done / p.total) : 100, rate, unit, last ? "0s" : FormatDuration(eta).c_str());
  }
  std::fflush(out_);
}

void ProgressPrinter::Finish() {
  if (out_ == nullptr) return;
  if (tty_ && drawn_) std::fputc('\n', out_);
  drawn_ = false;
  std::fflush(out_);
}

}  // namespace vircam
