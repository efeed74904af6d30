#pragma once
// Test helpers for remap: a smooth analytic function of the ray direction, and images of it seen
// by any camera (each pixel's value is the function at the pixel centre's ray).
#include <array>
#include <cmath>
#include <vector>

#include "engine/core/camera.h"
#include "engine/core/image.h"

namespace vircam::testing {

// Small versions of every model (so references run in milliseconds): sizes and focal lengths
// scale with `scale` (1: about 48 pixels across).
inline std::vector<Camera> SmallCameras(int scale) {
  const double k = scale;
  const int n = 48 * scale;
  return {
      Camera(n, n * 3 / 4, PinholeModel{30 * k, 30 * k, n / 2.0, n * 3 / 8.0}),
      Camera(n, n * 5 / 6, DoubleSphereModel{15 * k, 15 * k, n / 2.0, n * 5 / 12.0, -0.18, 0.59}, 195.0),
      Camera(n, n, DoubleSphereModel{12.5 * k, 12.5 * k, n / 2.0, n / 2.0, 0.5, 0.3}),
      Camera(n, n, KannalaBrandtModel{14 * k, 14 * k, n / 2.0, n / 2.0, {0.02, -0.005, 0.001, -0.0001}}),
      Camera(n, n, UnifiedModel{20 * k, 20 * k, n / 2.0, n / 2.0, 0.6}),
      Camera(n, n, ExtUnifiedModel{17.5 * k, 17.5 * k, n / 2.0, n / 2.0, 0.62, 1.1}, 200.0),
      Camera(n, n * 3 / 4, RadTanModel{18 * k, 18 * k, n / 2.0, n * 3 / 8.0, -0.35, 0.12, 0.002, -0.001, -0.015}),
      Camera(n, n, FovModel{28 * k, 28 * k, n / 2.0, n / 2.0, 2.0}, 200.0),
      Camera(n * 4 / 3, n * 2 / 3, EquirectModel{}),
  };
}

// Three smooth functions on the sphere with values in [0.1, 0.9] (scaled by `peak`).
inline std::array<double, 4> Analytic(const Vec3& d, double peak) {
  return {peak * (0.5 + 0.25 * d.x() + 0.15 * d.y() * d.z()), peak * (0.5 - 0.2 * d.y() + 0.2 * d.x() * d.z()),
          peak * (0.5 + 0.3 * d.z() * d.z() - 0.1 * d.x() - 0.1), peak * (0.6 + 0.2 * d.x() * d.y())};
}

inline double PeakOf(PixelType t) { return t == PixelType::U8 ? 255.0 : t == PixelType::U16 ? 65535.0 : 1.0; }

// The analytic function seen by `cam` (0 where the camera sees nothing).
inline Image RenderAnalytic(const Camera& cam, int channels, PixelType type) {
  Image img(cam.width(), cam.height(), channels, type);
  const double peak = PeakOf(type);
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      auto ray = cam.unproject({x + 0.5, y + 0.5});
      if (!ray) continue;
      auto v = Analytic(*ray, peak);
      for (int c = 0; c < channels; ++c) {
        if (type == PixelType::U8) img.at<uint8_t>(x, y, c) = uint8_t(std::lround(v[c]));
        if (type == PixelType::U16) img.at<uint16_t>(x, y, c) = uint16_t(std::lround(v[c]));
        if (type == PixelType::F32) img.at<float>(x, y, c) = float(v[c]);
      }
    }
  return img;
}

}  // namespace vircam::testing
