// The CPU reference of the remap (engine/ops/remap.h): plain double-precision code, one pixel at a
// time, written for clarity; tests compare the GPU kernel against it.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/ops/remap.h"

namespace vircam {
namespace {

struct Sampler {
  const Image& img;
  bool equirect;

  // One input pixel with the border rule: equirect wraps (and crosses the poles), others clamp.
  std::array<double, 4> Fetch(long x, long y) const {
    const long w = img.width, h = img.height;
    if (equirect) {
      if (y < 0) y = -1 - y, x += w / 2;
      else if (y >= h) y = 2 * h - 1 - y, x += w / 2;
      x = ((x % w) + w) % w;
    } else {
      x = std::clamp(x, 0L, w - 1);
      y = std::clamp(y, 0L, h - 1);
    }
    std::array<double, 4> v{};
    for (int c = 0; c < img.channels; ++c) v[c] = img.get(int(x), int(y), c);
    return v;
  }

  static double Cubic(double t, int i) {  // Catmull-Rom weight of tap i (-1..2) at offset t
    double x = std::abs(t - i);
    if (x < 1) return 1.5 * x * x * x - 2.5 * x * x + 1;
    if (x < 2) return -0.5 * x * x * x + 2.5 * x * x - 4 * x + 2;
    return 0;
  }

  std::array<double, 4> Sample(double u, double v, Interp interp) const {
    if (interp == Interp::Nearest) return Fetch(long(std::floor(u)), long(std::floor(v)));
    const double qx = u - 0.5, qy = v - 0.5;
    const long x0 = long(std::floor(qx)), y0 = long(std::floor(qy));
    const double tx = qx - x0, ty = qy - y0;
    std::array<double, 4> acc{};
    const int lo = interp == Interp::Bilinear ? 0 : -1, hi = interp == Interp::Bilinear ? 1 : 2;
    for (int j = lo; j <= hi; ++j)
      for (int i = lo; i <= hi; ++i) {
        double wgt = interp == Interp::Bilinear ? (i ? tx : 1 - tx) * (j ? ty : 1 - ty) : Cubic(tx, i) * Cubic(ty, j);
        auto p = Fetch(x0 + i, y0 + j);
        for (int c = 0; c < 4; ++c) acc[c] += wgt * p[c];
      }
    return acc;
  }
};

void Store(Image& img, int x, int y, const std::array<double, 4>& v) {
  for (int c = 0; c < img.channels; ++c) {
    switch (img.type) {
      case PixelType::U8: img.at<uint8_t>(x, y, c) = uint8_t(std::clamp(std::round(v[c]), 0.0, 255.0)); break;
      case PixelType::U16: img.at<uint16_t>(x, y, c) = uint16_t(std::clamp(std::round(v[c]), 0.0, 65535.0)); break;
      case PixelType::F32: img.at<float>(x, y, c) = float(v[c]); break;
    }
  }
}

}  // namespace

std::string_view InterpName(Interp i) {
  switch (i) {
    case Interp::Nearest: return "nearest";
    case Interp::Bilinear: return "bilinear";
    case Interp::Bicubic: return "bicubic";
  }
  return "?";
}

std::optional<Interp> InterpFromName(std::string_view s) {
  for (Interp i : {Interp::Nearest, Interp::Bilinear, Interp::Bicubic})
    if (s == InterpName(i)) return i;
  return std::nullopt;
}

RemapResult RemapCpu(const Image& input, const Camera& input_camera, const RemapOutput& output) {
  if (input.width != input_camera.width() || input.height != input_camera.height())
    throw std::invalid_argument("input image is " + std::to_string(input.width) + "x" + std::to_string(input.height) +
                                " but its camera is " + std::to_string(input_camera.width()) + "x" +
                                std::to_string(input_camera.height()));
  const Camera& out_cam = output.camera;
  RemapResult r{Image(out_cam.width(), out_cam.height(), input.channels, input.type),
                Image(out_cam.width(), out_cam.height(), 1, PixelType::U8)};
  Sampler sampler{input, input_camera.is_equirect()};
  for (int y = 0; y < out_cam.height(); ++y)
    for (int x = 0; x < out_cam.width(); ++x) {
      auto ray_out = out_cam.unproject({x + 0.5, y + 0.5});
      if (!ray_out) continue;
      auto px = input_camera.project(output.input_from_output * *ray_out);
      if (!px || (!input_camera.is_equirect() && !input_camera.in_image(*px))) continue;
      Store(r.image, x, y, sampler.Sample(px->x(), px->y(), output.interp));
      r.mask.at<uint8_t>(x, y, 0) = 255;
    }
  return r;
}

}  // namespace vircam
