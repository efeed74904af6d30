#include "host/synth/textures.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace vircam::synth {
namespace {

uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// A lattice value in [0, 1) for cell (x, y) of octave `o`.
float Lattice(uint64_t seed, int x, int y, int o) {
  uint64_t s = seed ^ (uint64_t(uint32_t(x)) << 32 | uint32_t(y)) ^ (uint64_t(o) * 0xd1b54a32d192ed03ull);
  SplitMix64(s);
  return float(SplitMix64(s) >> 40) * 0x1.0p-24f;
}

float Smooth(float t) { return t * t * (3 - 2 * t); }

// Value noise at (u, v) in [0, 1)^2 with `period` cells across, wrapping (seamless).
float ValueNoise(uint64_t seed, float u, float v, int period, int o) {
  const float x = u * float(period), y = v * float(period);
  const float fx = std::floor(x), fy = std::floor(y);
  const int ix = int(fx), iy = int(fy);
  auto w = [period](int i) { return ((i % period) + period) % period; };
  const float a = Smooth(x - fx), b = Smooth(y - fy);
  const float v00 = Lattice(seed, w(ix), w(iy), o), v10 = Lattice(seed, w(ix + 1), w(iy), o);
  const float v01 = Lattice(seed, w(ix), w(iy + 1), o), v11 = Lattice(seed, w(ix + 1), w(iy + 1), o);
  return (1 - b) * ((1 - a) * v00 + a * v10) + b * ((1 - a) * v01 + a * v11);
}

// fBm in [0, 1], amplitude halving per octave.
float Fbm(uint64_t seed, float u, float v, int period, int octaves) {
  float sum = 0, amp = 1, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * ValueNoise(seed, u, v, period << o, o);
    norm += amp;
    amp *= 0.5f;
  }
  return sum / norm;
}

uint8_t ToByte(float v) { return uint8_t(std::lround(std::clamp(v, 0.f, 1.f) * 255.f)); }

void Put(Image& im, int x, int y, const Rgb& c) {
  for (int k = 0; k < 3; ++k) im.at<uint8_t>(x, y, k) = ToByte(c[k]);
}

Rgb Lerp(const Rgb& a, const Rgb& b, float t) { return a + (b - a) * t; }

cv::Scalar Cv(const Rgb& c) { return cv::Scalar(c[0] * 255.0, c[1] * 255.0, c[2] * 255.0); }  // RGB order in the Mat

Image FromMat(const cv::Mat& m) {
  Image im(m.cols, m.rows, 3, PixelType::U8);
  for (int y = 0; y < m.rows; ++y) std::memcpy(&im.at<uint8_t>(0, y, 0), m.ptr(y), size_t(m.cols) * 3);
  return im;
}

Rgb RandomColor(Rng& rng, float lo = 0.05f, float hi = 0.95f) {
  return Rgb(float(rng.Uniform(lo, hi)), float(rng.Uniform(lo, hi)), float(rng.Uniform(lo, hi)));
}

const char kGlyphs[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789#&%@+?!";

std::string RandomWord(Rng& rng, int len) {
  std::string s;
  for (int i = 0; i < len; ++i) s += kGlyphs[rng.Int(int(sizeof(kGlyphs) - 1))];
  return s;
}

void CheckSize(int w, int h) {
  if (w < 16 || h < 16 || w > 8192 || h > 8192)
    throw std::invalid_argument("synth texture size " + std::to_string(w) + "x" + std::to_string(h) +
                                " is out of range (16..8192)");
}

}  // namespace

uint64_t Rng::Next() { return SplitMix64(state_); }
double Rng::Uniform() { return double(Next() >> 11) * 0x1.0p-53; }
double Rng::Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
int Rng::Int(int n) { return int(Uniform() * n); }
double Rng::Normal() {
  const double u1 = 1.0 - Uniform(), u2 = Uniform();  // u1 in (0, 1]
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

uint64_t MixSeed(uint64_t seed, uint64_t tag) {
  uint64_t s = seed ^ (tag * 0x9e3779b97f4a7c15ull + 0x632be59bd9b4e019ull);
  SplitMix64(s);
  return SplitMix64(s);
}

Image NoiseTexture(uint64_t seed, int size, const Rgb& a, const Rgb& b, int period, int octaves) {
  CheckSize(size, size);
  Image im(size, size, 3, PixelType::U8);
  const uint64_t s2 = MixSeed(seed, 1);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
      const float n = Fbm(seed, u, v, period, octaves);
      // Contrast-stretched so the texture spans most of a..b; fine speckle on top.
      const float t = std::clamp((n - 0.5f) * 2.2f + 0.5f, 0.f, 1.f);
      const float speck = ValueNoise(s2, u, v, size / 4, 9) - 0.5f;
      Put(im, x, y, Lerp(a, b, t) * (1.f + 0.25f * speck));
    }
  return im;
}

Image MarbleTexture(uint64_t seed, int size, const Rgb& base, const Rgb& vein) {
  CheckSize(size, size);
  Image im(size, size, 3, PixelType::U8);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
      const float warp = Fbm(seed, u, v, 4, 5);
      // Integer frequencies in u and v keep it seamless.
      const float s = std::sin(float(2 * M_PI) * (3 * u + 2 * v + 4 * warp));
      const float t = std::pow(1.f - std::abs(s), 6.f);
      const float shade = 0.85f + 0.3f * (Fbm(MixSeed(seed, 2), u, v, 16, 3) - 0.5f);
      Put(im, x, y, Lerp(base * shade, vein, t));
    }
  return im;
}

Image BrickTexture(uint64_t seed, int size, int rows, int cols, const Rgb& brick, const Rgb& mortar) {
  CheckSize(size, size);
  if (rows < 1 || cols < 1) throw std::invalid_argument("BrickTexture: rows and cols must be >= 1");
  Image im(size, size, 3, PixelType::U8);
  const float bh = float(size) / rows, bw = float(size) / cols, m = std::max(1.5f, size / 170.f);
  std::vector<Rgb> tint(size_t(rows * cols));
  Rng rng(seed);
  for (Rgb& t : tint) t = brick * float(rng.Uniform(0.6, 1.25)) + Rgb::Constant(float(rng.Uniform(-0.06, 0.06)));
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float fy = y + 0.5f;
      const int r = std::min(rows - 1, int(fy / bh));
      const float fx = std::fmod(x + 0.5f + (r % 2) * bw * 0.5f, float(size));
      const int c = std::min(cols - 1, int(fx / bw));
      const float lx = fx - c * bw, ly = fy - r * bh;
      const bool in_mortar = lx < m || ly < m;
      const float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
      const float n = Fbm(MixSeed(seed, 3), u, v, 32, 3);
      Put(im, x, y, in_mortar ? mortar * (0.8f + 0.4f * n) : tint[size_t(r * cols + c)] * (0.7f + 0.6f * n));
    }
  return im;
}

Image TileTexture(uint64_t seed, int size, int n, const Rgb& a, const Rgb& b, const Rgb& grout) {
  CheckSize(size, size);
  if (n < 1) throw std::invalid_argument("TileTexture: n must be >= 1");
  Rng rng(seed);
  const float ts = float(size) / n, g = std::max(1.5f, size / 200.f);
  struct TileStyle { Rgb color; int pattern; };
  std::vector<TileStyle> styles(size_t(n * n));
  for (TileStyle& s : styles) {
    s.color = Lerp(a, b, float(rng.Uniform())) * float(rng.Uniform(0.85, 1.1));
    s.pattern = rng.Int(5);  // 0, 1 plain; 2 cross; 3 diagonal; 4 inset square
  }
  Image im(size, size, 3, PixelType::U8);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const int tx = std::min(n - 1, int((x + 0.5f) / ts)), ty = std::min(n - 1, int((y + 0.5f) / ts));
      const float lx = (x + 0.5f - tx * ts) / ts, ly = (y + 0.5f - ty * ts) / ts;  // 0..1 in the tile
      const TileStyle& s = styles[size_t(ty * n + tx)];
      const float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
      const float noise = 0.8f + 0.4f * Fbm(MixSeed(seed, 4), u, v, 16, 4);
      Rgb c = s.color;
      const float w = 0.06f;
      if (s.pattern == 2 && (std::abs(lx - 0.5f) < w || std::abs(ly - 0.5f) < w)) c = Rgb(1, 1, 1) - s.color * 0.7f;
      if (s.pattern == 3 && std::abs(lx - ly) < w) c = s.color * 0.45f;
      if (s.pattern == 4 && std::max(std::abs(lx - 0.5f), std::abs(ly - 0.5f)) < 0.25f) c = Lerp(b, a, 0.5f) * 0.6f;
      const bool in_grout = (x + 0.5f - tx * ts) < g || (y + 0.5f - ty * ts) < g;
      Put(im, x, y, (in_grout ? grout : c) * noise);
    }
  return im;
}

Image PosterTexture(uint64_t seed, int width, int height) {
  CheckSize(width, height);
  Rng rng(seed);
  cv::Mat m(height, width, CV_8UC3);
  const Rgb top = RandomColor(rng), bottom = RandomColor(rng);
  for (int y = 0; y < height; ++y) {
    const Rgb c = Lerp(top, bottom, float(y) / float(height));
    m.row(y).setTo(Cv(c));
  }
  const int shapes = 10 + rng.Int(14);
  const double scale = std::min(width, height);
  for (int i = 0; i < shapes; ++i) {
    const cv::Scalar col = Cv(RandomColor(rng, 0.0f, 1.0f));
    const cv::Point p(rng.Int(width), rng.Int(height));
    const int r = int(scale * rng.Uniform(0.04, 0.22));
    const int thick = rng.Int(3) == 0 ? std::max(2, int(scale / 60)) : cv::FILLED;
    switch (rng.Int(4)) {
      case 0: cv::circle(m, p, r, col, thick, cv::LINE_AA); break;
      case 1: cv::rectangle(m, p, p + cv::Point(r, int(r * rng.Uniform(0.4, 1.6))), col, thick, cv::LINE_AA); break;
      case 2: {
        std::vector<cv::Point> tri{p, p + cv::Point(r, rng.Int(r + 1)), p + cv::Point(rng.Int(r + 1), r)};
        cv::fillConvexPoly(m, tri, col, cv::LINE_AA);
        break;
      }
      default: {
        const int stripes = 3 + rng.Int(5), sw = std::max(2, r / 6);
        for (int k = 0; k < stripes; ++k)
          cv::line(m, p + cv::Point(k * 2 * sw, 0), p + cv::Point(k * 2 * sw + r / 2, r), col, sw, cv::LINE_AA);
      }
    }
  }
  const int fonts[] = {cv::FONT_HERSHEY_SIMPLEX, cv::FONT_HERSHEY_DUPLEX, cv::FONT_HERSHEY_COMPLEX,
                       cv::FONT_HERSHEY_TRIPLEX, cv::FONT_HERSHEY_SCRIPT_SIMPLEX};
  // Headline: a band with big glyphs.
  const int band_y = int(height * rng.Uniform(0.05, 0.3));
  const double big = scale / 110.0;
  cv::rectangle(m, cv::Point(0, band_y), cv::Point(width, band_y + int(big * 32)), Cv(RandomColor(rng)), cv::FILLED);
  cv::putText(m, RandomWord(rng, 4 + rng.Int(4)), cv::Point(int(width * 0.05), band_y + int(big * 26)),
              fonts[rng.Int(5)], big, Cv(RandomColor(rng, 0.f, 1.f)), std::max(1, int(big * 2.5)), cv::LINE_AA);
  // Small print.
  const int lines = 3 + rng.Int(5);
  const double small = scale / 420.0;
  for (int l = 0; l < lines; ++l) {
    const int y = int(height * (0.55 + 0.4 * l / lines));
    cv::putText(m, RandomWord(rng, 6 + rng.Int(8)) + " " + RandomWord(rng, 3 + rng.Int(5)),
                cv::Point(int(width * 0.06), y), fonts[rng.Int(4)], small, Cv(RandomColor(rng, 0.f, 0.4f)),
                std::max(1, int(small * 2)), cv::LINE_AA);
  }
  cv::rectangle(m, cv::Point(0, 0), cv::Point(width - 1, height - 1), cv::Scalar(20, 20, 20), std::max(2, int(scale / 50)));
  return FromMat(m);
}

Image SignTexture(uint64_t seed, int width, int height, const std::string& text) {
  CheckSize(width, height);
  Rng rng(seed);
  const Rgb plate = RandomColor(rng, 0.05f, 0.6f);
  cv::Mat m(height, width, CV_8UC3, Cv(plate));
  const int border = std::max(2, height / 14);
  cv::rectangle(m, cv::Point(border, border), cv::Point(width - 1 - border, height - 1 - border),
                cv::Scalar(240, 240, 230), std::max(1, border / 2), cv::LINE_AA);
  // Pictogram on the left: an arrow in one of four directions, or a ring, or a cross.
  const int cx = height / 2 + border, cy = height / 2, r = height / 3;
  const cv::Scalar white(245, 245, 240);
  switch (rng.Int(4)) {
    case 0: cv::arrowedLine(m, {cx - r, cy}, {cx + r, cy}, white, std::max(2, r / 4), cv::LINE_AA, 0, 0.45); break;
    case 1: cv::arrowedLine(m, {cx + r, cy}, {cx - r, cy}, white, std::max(2, r / 4), cv::LINE_AA, 0, 0.45); break;
    case 2: cv::circle(m, {cx, cy}, r, white, std::max(2, r / 4), cv::LINE_AA); break;
    default:
      cv::line(m, {cx - r, cy}, {cx + r, cy}, white, std::max(2, r / 3), cv::LINE_AA);
      cv::line(m, {cx, cy - r}, {cx, cy + r}, white, std::max(2, r / 3), cv::LINE_AA);
  }
  const double fs = height / 48.0;
  int base = 0;
  const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, fs, std::max(1, int(fs * 2)), &base);
  const double fit = std::min(1.0, (width - 2.2 * cx) / std::max(1, ts.width));
  cv::putText(m, text, cv::Point(2 * cx, cy + int(ts.height * fit / 2)), cv::FONT_HERSHEY_DUPLEX, fs * fit, white,
              std::max(1, int(fs * fit * 2)), cv::LINE_AA);
  return FromMat(m);
}

Image WoodTexture(uint64_t seed, int size, int planks, const Rgb& light, const Rgb& dark) {
  CheckSize(size, size);
  if (planks < 1) throw std::invalid_argument("WoodTexture: planks must be >= 1");
  Rng rng(seed);
  struct Plank {
    float phase, tint, joint;         // grain phase, brightness, where the plank's end joint is (v)
    float kx[3], ky[3], kr[3];        // knots: centre (u, v) and radius
  };
  std::vector<Plank> ps(static_cast<size_t>(planks));
  const float pw = float(size) / planks;
  for (int i = 0; i < planks; ++i) {
    Plank& p = ps[size_t(i)];
    p.phase = float(rng.Uniform());
    p.tint = float(rng.Uniform(0.75, 1.2));
    p.joint = float(rng.Uniform());
    for (int k = 0; k < 3; ++k) {
      p.kx[k] = (float(i) + float(rng.Uniform(0.25, 0.75))) / planks;
      p.ky[k] = float(rng.Uniform());
      p.kr[k] = float(rng.Uniform(0.15, 0.4)) / planks;
    }
  }
  Image im(size, size, 3, PixelType::U8);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const int i = std::min(planks - 1, int((x + 0.5f) / pw));
      const Plank& p = ps[size_t(i)];
      const float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
      float warp = 3 * Fbm(MixSeed(seed, 5), u, v, 4, 4);
      float knot = 0;
      for (int k = 0; k < 3; ++k) {
        float dy = std::abs(v - p.ky[k]);
        dy = std::min(dy, 1 - dy);  // wraps
        const float d = std::hypot((u - p.kx[k]) * 1.0f, dy * 0.5f) / p.kr[k];
        if (d < 2.5f) warp += 1.5f * std::exp(-d * d);
        if (d < 1.f) knot = std::max(knot, 1 - d);
      }
      const float grain = 0.5f + 0.5f * std::sin(float(2 * M_PI) * (24 * u * planks / 4.f + warp + p.phase));
      const float fine = 0.7f + 0.6f * Fbm(MixSeed(seed, 6), u, v, 32, 3);
      const bool gap = (x + 0.5f - i * pw) < std::max(1.5f, size / 250.f) ||
                       std::abs(v - p.joint) < 0.004f;
      Rgb c = Lerp(light, dark, grain * 0.8f) * p.tint * fine;
      c = Lerp(c, dark * 0.35f, knot);
      Put(im, x, y, gap ? dark * 0.3f : c);
    }
  return im;
}

}  // namespace vircam::synth
