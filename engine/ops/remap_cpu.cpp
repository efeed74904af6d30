// The CPU reference of the remap (engine/ops/remap.h): plain double-precision code, one pixel at a
// time, written for clarity; tests compare the GPU kernel against it.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "engine/ops/remap.h"

namespace vircam::shared::f64 {
#include "shaders/shared/remap_layout.h"
}  // namespace vircam::shared::f64

namespace vircam {
namespace {

// A cube input's face tile, in pixels of one level: taps stay in it (s = 0: not a cube).
struct Tile {
  long x0 = 0, y0 = 0, s = 0;
};

// One mip level with the input's border rule: equirect wraps (and crosses the poles), a cube's
// taps stay in their face, others clamp.
std::array<double, 4> Fetch(const Image& img, bool equirect, long x, long y, const Tile& tile = {}) {
  const long w = img.width, h = img.height;
  if (tile.s > 0) {
    x = std::clamp(x, tile.x0, tile.x0 + tile.s - 1);
    y = std::clamp(y, tile.y0, tile.y0 + tile.s - 1);
  } else if (equirect) {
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

struct Sampler {
  const Image& img;
  bool equirect;
  std::vector<Image> levels = {};  // "aa" only: the mip pyramid (level 0 is a copy of img)
  const Camera* cube = nullptr;    // the input camera if it is a cube map
  Tile tile = {};                  // level 0: the face tile of the sample being taken

  // The face tile of level-0 position (u, v) at level l.
  Tile TileAt(double u, double v, int l) const {
    if (!cube) return {};
    const auto& p = cube->params();
    const shared::f64::real2 q(u, v);
    return {shared::f64::cube_tile_x0(p, q) >> l, shared::f64::cube_tile_y0(p, q) >> l,
            long(shared::f64::cube_face_size(p)) >> l};
  }

  std::array<double, 4> Fetch(long x, long y) const { return vircam::Fetch(img, equirect, x, y, tile); }

  static double Cubic(double t, int i) {  // Catmull-Rom weight of tap i (-1..2) at offset t
    double x = std::abs(t - i);
    if (x < 1) return 1.5 * x * x * x - 2.5 * x * x + 1;
    if (x < 2) return -0.5 * x * x * x + 2.5 * x * x - 4 * x + 2;
    return 0;
  }
  static double Lanczos3(double x) {  // sinc(x) sinc(x / 3) on |x| < 3
    x = std::abs(x);
    if (x < 1e-8) return 1;
    if (x >= 3) return 0;
    const double px = std::numbers::pi * x;
    return 3 * std::sin(px) * std::sin(px / 3) / (px * px);
  }

  // Bilinear on mip level l at level-0 position (u, v).
  std::array<double, 4> Bilinear(int l, double u, double v) const {
    const Image& im = levels[l];
    const double s = 1.0 / double(1 << l);
    const double qx = u * s - 0.5, qy = v * s - 0.5;
    const long x0 = long(std::floor(qx)), y0 = long(std::floor(qy));
    const double tx = qx - x0, ty = qy - y0;
    const Tile t = TileAt(u, v, l);
    std::array<double, 4> acc{};
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 1; ++i) {
        const double wgt = (i ? tx : 1 - tx) * (j ? ty : 1 - ty);
        auto p = vircam::Fetch(im, equirect, x0 + i, y0 + j, t);
        for (int c = 0; c < 4; ++c) acc[c] += wgt * p[c];
      }
    return acc;
  }

  // "aa": the probe grid of shaders/shared/aa_filter.h over the footprint (a, b) at p.
  std::array<double, 4> SampleAa(const Vec2& p, const Vec2& a, const Vec2& b) const {
    int na = 1, nb = 1;
    double lod = 0;
    shared::f64::real2 sa, sb;
    shared::f64::aa_plan({a.x(), a.y()}, {b.x(), b.y()}, int(levels.size()), na, nb, sa, sb, lod);
    const int l0 = int(std::floor(lod));
    const int l1 = std::min(l0 + 1, int(levels.size()) - 1);
    const double t = lod - l0;
    std::array<double, 4> acc{};
    for (int j = 0; j < nb; ++j)
      for (int i = 0; i < na; ++i) {
        const Vec2 q0 = p + Vec2(sa.x, sa.y) * (i - 0.5 * (na - 1)) + Vec2(sb.x, sb.y) * (j - 0.5 * (nb - 1));
        const auto qf = shared::f64::aa_fold({q0.x(), q0.y()}, img.width, img.height, equirect);
        const Vec2 q(qf.x, qf.y);
        auto v0 = Bilinear(l0, q.x(), q.y()), v1 = Bilinear(l1, q.x(), q.y());
        for (int c = 0; c < 4; ++c) acc[c] += (1 - t) * v0[c] + t * v1[c];
      }
    for (double& v : acc) v /= double(na * nb);
    return acc;
  }

  std::array<double, 4> Sample(double u, double v, Interp interp) {
    tile = TileAt(u, v, 0);
    if (interp == Interp::Nearest) return Fetch(long(std::floor(u)), long(std::floor(v)));
    const double qx = u - 0.5, qy = v - 0.5;
    const long x0 = long(std::floor(qx)), y0 = long(std::floor(qy));
    const double tx = qx - x0, ty = qy - y0;
    std::array<double, 4> acc{};
    if (interp == Interp::Lanczos3) {
      // Weights normalized per axis (they sum to 1 only approximately), as the kernel does.
      double wx[6], wy[6], sx = 0, sy = 0;
      for (int i = 0; i < 6; ++i) sx += wx[i] = Lanczos3(tx - (i - 2)), sy += wy[i] = Lanczos3(ty - (i - 2));
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i) {
          auto p = Fetch(x0 + i - 2, y0 + j - 2);
          for (int c = 0; c < 4; ++c) acc[c] += wx[i] / sx * wy[j] / sy * p[c];
        }
      return acc;
    }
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
    case Interp::Aa: return "aa";
    case Interp::Lanczos3: return "lanczos3";
  }
  return "?";
}

std::vector<std::string_view> InterpNames() {
  std::vector<std::string_view> names;
  for (Interp i : {Interp::Nearest, Interp::Bilinear, Interp::Bicubic, Interp::Aa, Interp::Lanczos3})
    names.push_back(InterpName(i));
  return names;
}

std::optional<Interp> InterpFromName(std::string_view s) {
  for (Interp i : {Interp::Nearest, Interp::Bilinear, Interp::Bicubic, Interp::Aa, Interp::Lanczos3})
    if (s == InterpName(i)) return i;
  return std::nullopt;
}

int MipLevelCount(int width, int height) {
  int levels = 1;
  while (levels < REMAP_MAX_LEVELS && width % 2 == 0 && height % 2 == 0) width /= 2, height /= 2, ++levels;
  return levels;
}

std::vector<Image> MipLevels(const Image& image) {
  std::vector<Image> levels{image};
  const int n = MipLevelCount(image.width, image.height);
  for (int l = 1; l < n; ++l) {
    const Image& src = levels.back();
    Image dst(src.width / 2, src.height / 2, src.channels, src.type);
    for (int y = 0; y < dst.height; ++y)
      for (int x = 0; x < dst.width; ++x)
        for (int c = 0; c < dst.channels; ++c) {
          const int x0 = 2 * x, y0 = 2 * y;
          if (src.type == PixelType::F32) {
            // In float and in this order, as the kernel computes it.
            const float s = (src.at<float>(x0, y0, c) + src.at<float>(x0 + 1, y0, c)) +
                            (src.at<float>(x0, y0 + 1, c) + src.at<float>(x0 + 1, y0 + 1, c));
            dst.at<float>(x, y, c) = s * 0.25f;
          } else {
            const long s = long(src.get(x0, y0, c)) + long(src.get(x0 + 1, y0, c)) + long(src.get(x0, y0 + 1, c)) +
                           long(src.get(x0 + 1, y0 + 1, c));
            if (src.type == PixelType::U8) dst.at<uint8_t>(x, y, c) = uint8_t((s + 2) / 4);
            else dst.at<uint16_t>(x, y, c) = uint16_t((s + 2) / 4);
          }
        }
    levels.push_back(std::move(dst));
  }
  return levels;
}

namespace {

// The remap's loop over output pixels; position(u, v) maps an output position to the input's.
template <class Position>
void RemapPixels(RemapResult& r, const Camera& input_camera, const RemapOutput& output, Sampler& sampler,
                 const Position& position) {
  const Camera& out_cam = output.camera;
  const bool aa = output.interp == Interp::Aa;
  // d px_in / d px_out along one axis by a forward difference a quarter pixel long (it stays in
  // the pixel, so in the same cube face or fisheye circle); 0 where the neighbour is not seen.
  // An equirect's difference is taken across the seam the short way round.
  const double h = REMAP_AA_STEP;
  auto derivative = [&](const Vec2& p, const std::optional<Vec2>& q) -> Vec2 {
    if (!q) return Vec2::Zero();
    Vec2 d = (*q - p) / h;
    if (input_camera.is_equirect()) {
      const double w = input_camera.width();
      d.x() -= w / h * std::round(d.x() * h / w);
    }
    return d;
  };
  for (int y = 0; y < out_cam.height(); ++y)
    for (int x = 0; x < out_cam.width(); ++x) {
      auto px = position(x + 0.5, y + 0.5);
      if (!px || (!input_camera.is_equirect() && !input_camera.in_image(*px))) continue;
      if (aa) {
        const Vec2 a = derivative(*px, position(x + 0.5 + h, y + 0.5));
        const Vec2 b = derivative(*px, position(x + 0.5, y + 0.5 + h));
        Store(r.image, x, y, sampler.SampleAa(*px, a, b));
      } else {
        Store(r.image, x, y, sampler.Sample(px->x(), px->y(), output.interp));
      }
      r.mask.at<uint8_t>(x, y, 0) = 255;
    }
}

}  // namespace

RemapResult RemapCpu(const Image& input, const Camera& input_camera, const RemapOutput& output) {
  if (input.width != input_camera.width() || input.height != input_camera.height())
    throw std::invalid_argument("input image is " + std::to_string(input.width) + "x" + std::to_string(input.height) +
                                " but its camera is " + std::to_string(input_camera.width()) + "x" +
                                std::to_string(input_camera.height()));
  const Camera& out_cam = output.camera;
  RemapResult r{Image(out_cam.width(), out_cam.height(), input.channels, input.type),
                Image(out_cam.width(), out_cam.height(), 1, PixelType::U8)};
  Sampler sampler{input, input_camera.is_equirect()};
  if (std::holds_alternative<CubeModel>(input_camera.model())) sampler.cube = &input_camera;
  const bool aa = output.interp == Interp::Aa;
  if (aa) sampler.levels = MipLevels(input);
  // The two cameras' models are chosen here, once per image (Camera::VisitMath): the loop is
  // compiled for each pair of models, with their math inlined.
  out_cam.VisitMath([&](const auto& out_math) {
    input_camera.VisitMath([&](const auto& in_math) {
      auto position = [&](double u, double v) -> std::optional<Vec2> {
        auto ray_out = out_math.unproject({u, v});
        if (!ray_out) return std::nullopt;
        return in_math.project(output.input_from_output * *ray_out);
      };
      RemapPixels(r, input_camera, output, sampler, position);
    });
  });
  return r;
}

}  // namespace vircam
