#include "host/io/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vircam {
namespace {

double ToUnit(const Image& im, int x, int y, int c) {
  double v = im.get(x, y, c);
  return im.type == PixelType::U8 ? v / 255.0 : im.type == PixelType::U16 ? v / 65535.0 : v;
}

// Value of channel c of `im` on the sheet's channel layout (gray -> RGB, opaque alpha).
double Channel(const Image& im, int x, int y, int c) {
  if (c == 3) return im.channels == 4 ? ToUnit(im, x, y, 3) : 1.0;
  if (im.channels < 3) return ToUnit(im, x, y, 0);
  return ToUnit(im, x, y, c);
}

}  // namespace

Image MakeContactSheet(std::span<const Image* const> tiles, int tile_height, int gap) {
  if (tiles.empty()) throw std::invalid_argument("contact sheet needs at least one image");
  int channels = 1;
  for (const Image* t : tiles) channels = std::max(channels, t->channels);
  if (channels == 2) channels = 3;
  std::vector<int> widths;
  int total = gap;
  for (const Image* t : tiles) {
    int h = std::min(tile_height, t->height);
    int w = std::max(1, int(std::lround(double(t->width) * h / t->height)));
    widths.push_back(w);
    total += w + gap;
  }
  Image sheet(total, tile_height + 2 * gap, channels, PixelType::U8);
  std::fill(sheet.data.begin(), sheet.data.end(), std::byte{24});
  int x0 = gap;
  for (size_t i = 0; i < tiles.size(); ++i) {
    const Image& t = *tiles[i];
    const int w = widths[i], h = std::min(tile_height, t.height);
    const int y0 = gap + (tile_height - h) / 2;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        // Box filter over the source pixels this sheet pixel covers.
        int sx0 = x * t.width / w, sx1 = std::max(sx0 + 1, (x + 1) * t.width / w);
        int sy0 = y * t.height / h, sy1 = std::max(sy0 + 1, (y + 1) * t.height / h);
        for (int c = 0; c < channels; ++c) {
          double acc = 0;
          for (int sy = sy0; sy < sy1; ++sy)
            for (int sx = sx0; sx < sx1; ++sx) acc += Channel(t, sx, sy, c);
          acc /= double((sx1 - sx0) * (sy1 - sy0));
          sheet.at<uint8_t>(x0 + x, y0 + y, c) = uint8_t(std::clamp(std::lround(acc * 255.0), 0L, 255L));
        }
      }
    x0 += w + gap;
  }
  return sheet;
}

Image MakeContactGrid(std::span<const std::vector<const Image*>> rows, int tile_height, int gap) {
  std::vector<Image> sheets;
  for (const auto& r : rows)
    if (!r.empty()) sheets.push_back(MakeContactSheet(r, tile_height, gap));
  if (sheets.empty()) throw std::invalid_argument("contact grid needs at least one image");
  int width = 0, height = gap, channels = 1;
  for (const Image& s : sheets) {
    width = std::max(width, s.width);
    height += s.height - gap;  // rows share the gap between them
    channels = std::max(channels, s.channels);
  }
  Image grid(width, height, channels, PixelType::U8);
  std::fill(grid.data.begin(), grid.data.end(), std::byte{24});
  int y0 = 0;
  for (const Image& s : sheets) {
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x)
        for (int c = 0; c < channels; ++c)
          grid.at<uint8_t>(x, y0 + y, c) = s.at<uint8_t>(x, y, std::min(c, s.channels - 1));
    y0 += s.height - gap;
  }
  return grid;
}

Image DepthPreview(const Image& depth) {
  if (depth.type != PixelType::F32 || depth.channels != 1)
    throw std::invalid_argument("depth preview: expected a 1-channel float depth map");
  float lo = INFINITY, hi = 0;
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.at<float>(x, y, 0);
      if (d > 0 && std::isfinite(d)) lo = std::min(lo, d), hi = std::max(hi, d);
    }
  Image out(depth.width, depth.height, 1, PixelType::U8);
  const double span = hi > lo ? std::log(double(hi) / lo) : 1.0;
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.at<float>(x, y, 0);
      if (!(d > 0 && std::isfinite(d))) continue;  // stays 0: no hit
      const double f = hi > lo ? std::log(double(d) / lo) / span : 0.0;  // 0 near .. 1 far
      out.at<uint8_t>(x, y, 0) = uint8_t(std::lround(255.0 - 215.0 * f));  // 255 near .. 40 far
    }
  return out;
}

}  // namespace vircam
