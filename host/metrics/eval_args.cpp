#include "host/metrics/eval_args.h"

#include <climits>
#include <stdexcept>

namespace vircam {
namespace {

double ParseNumber(const std::string& s, const std::string& option) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || s.empty()) throw std::invalid_argument(option + ": \"" + s + "\" is not a number");
  return v;
}

}  // namespace

std::vector<AccuracyThreshold> ParseThresholds(const std::vector<std::string>& items) {
  std::vector<AccuracyThreshold> out;
  for (const std::string& t : items) {
    const size_t colon = t.find(':');
    if (colon == std::string::npos) throw std::invalid_argument("--thresholds: \"" + t + "\" is not metres:degrees");
    out.push_back({ParseNumber(t.substr(0, colon), "--thresholds"), ParseNumber(t.substr(colon + 1), "--thresholds")});
  }
  return out;
}

std::vector<int> ParseKs(const std::vector<std::string>& items) {
  std::vector<int> out;
  for (const std::string& k : items) {
    const double v = ParseNumber(k, "--k");
    // Range first: converting a double outside int's range is undefined (found by tests/fuzz).
    if (!(v >= INT_MIN && v <= INT_MAX) || v != double(int(v))) throw std::invalid_argument("--k: \"" + k + "\" is not an integer");
    out.push_back(int(v));
  }
  return out;
}

}  // namespace vircam
