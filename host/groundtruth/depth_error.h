#pragma once
// The error of depth maps rendered from a reconstructed mesh against exact depth
// (docs/ground_truth.md): per pixel |test - exact| where both hit; a hole where the exact depth
// hits and the test misses (0); an extra where the test hits and the exact one misses (sky).
#include <vector>

#include "engine/core/image.h"

namespace vircam::groundtruth {

// Accumulated over any number of depth-map pairs.
struct DepthErrorAccumulator {
  std::vector<float> errors;  // m, one per pixel where both hit
  size_t exact_hits = 0;      // pixels where the exact depth hits
  size_t holes = 0;           // ... and the test misses
  size_t extras = 0;          // the test hits, the exact misses

  // Both one-channel float, the same size (std::invalid_argument otherwise).
  void Add(const Image& exact, const Image& test);
};

struct DepthErrorSummary {
  double median = 0, p95 = 0, mean = 0;  // m, absolute error over the pixels where both hit
  double within_1cm = 0, within_5cm = 0;  // shares of the exact hits (holes count as misses)
  double holes = 0;                      // share of the exact hits
  double extras = 0;                     // share of all pixels compared
  size_t pixels = 0, both_hit = 0;
};
DepthErrorSummary Summarize(const DepthErrorAccumulator& a, size_t pixels_compared);

// A picture of one pair: RGB8, the absolute error coloured on a log scale from 1 mm (dark green)
// through 1 cm (yellow) and 5 cm (orange) to >= 20 cm (red); holes blue, extras magenta, where
// neither hits black.
Image ErrorMap(const Image& exact, const Image& test);
// Depth as grey for the picture (near bright, 0 black), over [0, max_depth].
Image DepthPicture(const Image& depth, float max_depth);

}  // namespace vircam::groundtruth
