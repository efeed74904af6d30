#include "host/groundtruth/depth_error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vircam::groundtruth {
namespace {

void CheckPair(const Image& exact, const Image& test) {
  if (exact.channels != 1 || test.channels != 1 || exact.type != PixelType::F32 || test.type != PixelType::F32)
    throw std::invalid_argument("depth maps must be one-channel float");
  if (exact.width != test.width || exact.height != test.height)
    throw std::invalid_argument("depth maps differ in size (" + std::to_string(exact.width) + "x" +
                                std::to_string(exact.height) + " vs " + std::to_string(test.width) + "x" +
                                std::to_string(test.height) + ")");
}

bool Hit(float d) { return std::isfinite(d) && d > 0; }

}  // namespace

void DepthErrorAccumulator::Add(const Image& exact, const Image& test) {
  CheckPair(exact, test);
  const size_t n = size_t(exact.width) * exact.height;
  const float* e = exact.ptr<float>();
  const float* t = test.ptr<float>();
  for (size_t i = 0; i < n; ++i) {
    if (Hit(e[i])) {
      ++exact_hits;
      if (Hit(t[i])) errors.push_back(std::abs(t[i] - e[i]));
      else ++holes;
    } else if (Hit(t[i])) {
      ++extras;
    }
  }
}

DepthErrorSummary Summarize(const DepthErrorAccumulator& a, size_t pixels_compared) {
  DepthErrorSummary s;
  s.pixels = pixels_compared;
  s.both_hit = a.errors.size();
  if (!a.errors.empty()) {
    std::vector<float> v = a.errors;
    const size_t mid = v.size() / 2, p95 = std::min(v.size() - 1, v.size() * 95 / 100);
    std::nth_element(v.begin(), v.begin() + mid, v.end());
    s.median = v[mid];
    std::nth_element(v.begin(), v.begin() + p95, v.end());
    s.p95 = v[p95];
    double sum = 0;
    size_t in1 = 0, in5 = 0;
    for (float x : v) {
      sum += x;
      in1 += x <= 0.01f;
      in5 += x <= 0.05f;
    }
    s.mean = sum / v.size();
    if (a.exact_hits) {
      s.within_1cm = double(in1) / a.exact_hits;
      s.within_5cm = double(in5) / a.exact_hits;
    }
  }
  if (a.exact_hits) s.holes = double(a.holes) / a.exact_hits;
  if (pixels_compared) s.extras = double(a.extras) / pixels_compared;
  return s;
}

Image ErrorMap(const Image& exact, const Image& test) {
  CheckPair(exact, test);
  Image out(exact.width, exact.height, 3, PixelType::U8);
  // Stops of the log scale: (log10 error in m, colour).
  struct Stop {
    float x, r, g, b;
  };
  constexpr Stop kStops[] = {{-3.f, 0, 90, 0}, {-2.f, 240, 230, 0}, {std::log10(0.05f), 255, 140, 0}, {std::log10(0.2f), 220, 0, 0}};
  for (int y = 0; y < exact.height; ++y)
    for (int x = 0; x < exact.width; ++x) {
      const float e = exact.at<float>(x, y, 0), t = test.at<float>(x, y, 0);
      float rgb[3] = {0, 0, 0};
      if (Hit(e) && !Hit(t)) {
        rgb[0] = 30, rgb[1] = 80, rgb[2] = 255;
      } else if (!Hit(e) && Hit(t)) {
        rgb[0] = 230, rgb[2] = 230;
      } else if (Hit(e)) {
        const float l = std::clamp(std::log10(std::max(std::abs(t - e), 1e-4f)), kStops[0].x, kStops[3].x);
        int k = 0;
        while (k < 2 && l > kStops[k + 1].x) ++k;
        const float s = (l - kStops[k].x) / (kStops[k + 1].x - kStops[k].x);
        rgb[0] = kStops[k].r + s * (kStops[k + 1].r - kStops[k].r);
        rgb[1] = kStops[k].g + s * (kStops[k + 1].g - kStops[k].g);
        rgb[2] = kStops[k].b + s * (kStops[k + 1].b - kStops[k].b);
      }
      for (int c = 0; c < 3; ++c) out.at<uint8_t>(x, y, c) = static_cast<uint8_t>(std::lround(rgb[c]));
    }
  return out;
}

Image DepthPicture(const Image& depth, float max_depth) {
  Image out(depth.width, depth.height, 3, PixelType::U8);
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.at<float>(x, y, 0);
      const uint8_t g = Hit(d) ? static_cast<uint8_t>(std::lround(255 * (1 - std::clamp(d / max_depth, 0.f, 1.f)) * 0.85 + 38)) : 0;
      for (int c = 0; c < 3; ++c) out.at<uint8_t>(x, y, c) = g;
    }
  return out;
}

}  // namespace vircam::groundtruth
