// The analytic ground truth of engine/ops/remap_quality.h.
#include "engine/ops/remap_quality.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <thread>
#include <vector>

namespace vircam::quality {
namespace {

constexpr double kPi = std::numbers::pi;

// Rows [0, rows) split over threads.
void ParallelRows(int rows, int threads, const std::function<void(int)>& row) {
  threads = std::clamp(threads, 1, 16);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int y = t; y < rows; y += threads) row(y);
    });
  for (auto& th : pool) th.join();
}

double Value(const Image& im, int x, int y) {
  const double v = im.get(x, y, 0);
  return im.type == PixelType::U8 ? v / 255.0 : im.type == PixelType::U16 ? v / 65535.0 : v;
}

}  // namespace

double PatternValue(const Vec3& d, int width) {
  // theta: one input pixel at the equator; a wave of wavelength L input pixels has k = 2 pi / (L theta).
  const double theta = 2 * kPi / width;
  struct Wave { double wavelength_px, amplitude; Vec3 u; double phase; };
  static const Wave kWaves[] = {
      {48, 0.15, Vec3(0.48, 0.36, 0.80).normalized(), 0.3}, {24, 0.15, Vec3(-0.70, 0.10, 0.71).normalized(), 1.1},
      {5, 0.10, Vec3(0.20, -0.90, 0.39).normalized(), 2.0}, {3, 0.10, Vec3(0.84, 0.50, -0.21).normalized(), 0.7},
  };
  double v = 0.5;
  for (const Wave& w : kWaves) v += w.amplitude * std::sin(2 * kPi / (w.wavelength_px * theta) * w.u.dot(d) + w.phase);
  return v;
}

Image RenderPatternPanorama(int width, int supersample, int threads) {
  if (width < 4 || width % 2 != 0) throw std::invalid_argument("pattern panorama width must be even and >= 4");
  const int height = width / 2;
  const Camera pano = Camera::Equirect(width, height);
  Image img(width, height, 1, PixelType::F32);
  const int s = std::max(1, supersample);
  pano.VisitMath([&](const auto& math) {  // the model chosen once, not per pixel
    ParallelRows(height, threads, [&](int y) {
      for (int x = 0; x < width; ++x) {
        double sum = 0;
        for (int j = 0; j < s; ++j)
          for (int i = 0; i < s; ++i) sum += PatternValue(*math.unproject({x + (i + 0.5) / s, y + (j + 0.5) / s}), width);
        img.at<float>(x, y, 0) = float(sum / (s * s));
      }
    });
  });
  return img;
}

Truth RenderPatternTruth(const Camera& camera, const Mat3& input_from_output, int pano_width, int n, int threads) {
  Truth t{Image(camera.width(), camera.height(), 1, PixelType::F32),
          Image(camera.width(), camera.height(), 1, PixelType::U8)};
  camera.VisitMath([&](const auto& math) {  // the model chosen once, not per pixel
    ParallelRows(camera.height(), threads, [&](int y) {
      for (int x = 0; x < camera.width(); ++x) {
        if (!math.unproject({x + 0.5, y + 0.5})) continue;
        double sum = 0;
        int count = 0;
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) {
            auto ray = math.unproject({x + (i + 0.5) / n, y + (j + 0.5) / n});
            if (!ray) continue;
            sum += PatternValue(input_from_output * *ray, pano_width);
            ++count;
          }
        t.image.at<float>(x, y, 0) = float(sum / std::max(count, 1));
        t.mask.at<uint8_t>(x, y, 0) = 255;
      }
    });
  });
  return t;
}

double RmsDifference(const Image& a, const Image& a_mask, const Image& b, const Image& b_mask) {
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (!a_mask.at<uint8_t>(x, y, 0) || !b_mask.at<uint8_t>(x, y, 0)) continue;
      const double d = Value(a, x, y) - Value(b, x, y);
      sum += d * d;
      ++n;
    }
  return n ? std::sqrt(sum / double(n)) : 0.0;
}

double Psnr(const Image& image, const Image& mask, const Truth& truth) {
  const double rms = RmsDifference(image, mask, truth.image, truth.mask);
  return rms > 0 ? -20 * std::log10(rms) : std::numeric_limits<double>::infinity();
}

std::optional<Camera> EvaluationCamera(std::string_view name, double m, int pano_width) {
  const double pixel = m * 2 * kPi / pano_width;  // radians per output pixel at the centre
  if (name == "pinhole") {
    const double f = 1 / std::tan(pixel);
    const int size = std::max(8, 2 * int(std::lround(std::tan(30 * kPi / 180) * f)));
    return Camera(size, size, PinholeModel{f, f, size / 2.0, size / 2.0});
  }
  if (name == "fisheye3") {
    // The preset's focal, scaled: near the centre a Double Sphere pixel spans 1 / f_eff radians,
    // measured here by unprojecting the preset's centre pixel.
    const DoubleSphereModel preset{313.5, 313.5, 640, 512, -0.18, 0.59};
    const Camera full(1280, 1024, preset, 195.0);
    const Vec3 r0 = *full.unproject({640, 512}), r1 = *full.unproject({641, 512});
    const double preset_pixel = std::acos(std::clamp(r0.dot(r1), -1.0, 1.0));
    const double s = preset_pixel / pixel;
    const int w = std::max(8, 2 * int(std::lround(640 * s))), h = std::max(8, 2 * int(std::lround(512 * s)));
    return Camera(w, h, DoubleSphereModel{313.5 * s, 313.5 * s, w / 2.0, h / 2.0, -0.18, 0.59}, 195.0);
  }
  return std::nullopt;
}

}  // namespace vircam::quality
