#pragma once
// A tiny scene with exact ground truth for retrieval and localization tests, ray-cast on the CPU:
// a closed box corridor (|x| <= 4, |y| <= 2.5, |z| <= 12 m) in four 6 m segments along z, each
// with its own kind of pattern on its walls, floor and ceiling (blobs, checks, stripes, dots, all
// over fine value noise), so the places look different to a bag of local features while every
// view stays well textured for matching.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/camera.h"
#include "engine/core/image.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"

namespace vircam::testing {

struct TexturedCorridor {
  Eigen::Vector3d half{4, 2.5, 12};
  double segment = 6;  // metres along z per pattern

  static double Hash(int x, int y, int seed) {
    uint32_t h = uint32_t(x) * 374761393u + uint32_t(y) * 668265263u + uint32_t(seed) * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return double((h ^ (h >> 16)) & 0xffffu) / 65535.0;
  }
  static double ValueNoise(double u, double v, int seed) {
    const double fu = std::floor(u), fv = std::floor(v);
    const int x = int(fu), y = int(fv);
    auto s = [](double t) { return t * t * (3 - 2 * t); };
    const double a = s(u - fu), b = s(v - fv);
    return (1 - b) * ((1 - a) * Hash(x, y, seed) + a * Hash(x + 1, y, seed)) + b * ((1 - a) * Hash(x, y + 1, seed) + a * Hash(x + 1, y + 1, seed));
  }

  // Range along the unit ray `d` from `o` (inside) to the walls, and the texture there (0..1).
  std::pair<double, double> Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double t = INFINITY;
    int axis = 0, sign = 0;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) continue;
      const double tk = ((d[k] > 0 ? half[k] : -half[k]) - o[k]) / d[k];
      if (tk > 0 && tk < t) t = tk, axis = k, sign = d[k] > 0;
    }
    const Eigen::Vector3d p = o + t * d;
    const double u = p[(axis + 1) % 3], v = p[(axis + 2) % 3];
    const int seg = std::clamp(int(std::floor((p.z() + half.z()) / segment)), 0, 3);
    const int seed = (axis * 2 + sign) * 16 + seg;
    double pattern = ValueNoise(u / 0.3, v / 0.3, seed + 101);  // blobs; end walls too
    if (axis != 2) {
      switch (seg) {
        case 1: pattern = (int(std::floor(u / 0.35)) + int(std::floor(v / 0.35))) % 2 ? 0.9 : 0.1; break;
        case 2: pattern = 0.5 + 0.5 * std::sin(2 * M_PI * (0.8 * u + 0.6 * v) / 0.25); break;
        case 3: {
          const double du = u / 0.4 - std::round(u / 0.4), dv = v / 0.4 - std::round(v / 0.4);
          pattern = du * du + dv * dv < 0.09 ? 0.95 : 0.15;
          break;
        }
        default: break;
      }
    }
    const double tex = 0.55 * pattern + 0.45 * ValueNoise(u / 0.05, v / 0.05, seed + 7);
    return {t, tex};
  }

  // The grey image a camera at `cam_from_world` sees, and (if asked) its range map.
  Image Render(const Camera& cam, const Pose& cam_from_world, Image* range = nullptr) const {
    Image img(cam.width(), cam.height(), 1, PixelType::U8);
    if (range) *range = Image(cam.width(), cam.height(), 1, PixelType::F32);
    const Eigen::Matrix3d r_wc = cam_from_world.rotation.conjugate().toRotationMatrix();
    const Eigen::Vector3d c = cam_from_world.center_in_world();
    for (int y = 0; y < cam.height(); ++y)
      for (int x = 0; x < cam.width(); ++x) {
        const auto ray = cam.unproject(Eigen::Vector2d(x + 0.5, y + 0.5));
        if (!ray) continue;
        const auto [t, tex] = Cast(c, r_wc * *ray);
        img.at<uint8_t>(x, y, 0) = uint8_t(std::lround(std::clamp(tex, 0.0, 1.0) * 255));
        if (range) range->at<float>(x, y, 0) = float(t);
      }
    return img;
  }
};

// A camera at `centre` turned `yaw_deg` about the vertical (y) axis.
inline Pose PoseAt(double yaw_deg, const Eigen::Vector3d& centre) {
  return Pose::FromWorldFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY())), centre);
}

}  // namespace vircam::testing
