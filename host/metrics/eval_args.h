#pragma once
// vircam eval's --thresholds and --k lists (docs/cli.md), parsed apart from the CLI so that the
// parser builds on its own (tests/fuzz). Both throw std::invalid_argument naming the option and
// the bad item.
#include <string>
#include <vector>

#include "host/metrics/metrics.h"

namespace vircam {

// "metres:degrees" items, e.g. {"0.25:2", "5:10"}.
std::vector<AccuracyThreshold> ParseThresholds(const std::vector<std::string>& items);
// Integer items, e.g. {"1", "5", "10"}.
std::vector<int> ParseKs(const std::vector<std::string>& items);

}  // namespace vircam
