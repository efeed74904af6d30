#pragma once
// A CPU image: tightly packed, row-major, interleaved channels; row 0 is the top row.
// Pixel (i, j) (column i, row j) covers [i, i+1) x [j, j+1) in continuous pixel coordinates, so its
// centre is (i + 0.5, j + 0.5) (docs/conventions.md).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace vircam {

enum class PixelType : uint32_t { U8 = 0, U16 = 1, F32 = 2 };

constexpr size_t BytesPerChannel(PixelType t) { return t == PixelType::U8 ? 1 : t == PixelType::U16 ? 2 : 4; }
const char* PixelTypeName(PixelType t);

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;  // 1..4
  PixelType type = PixelType::U8;
  std::vector<std::byte> data;

  Image() = default;
  Image(int w, int h, int c, PixelType t) : width(w), height(h), channels(c), type(t) {
    if (w <= 0 || h <= 0 || c < 1 || c > 4)
      throw std::invalid_argument("image size " + std::to_string(w) + "x" + std::to_string(h) + "x" +
                                  std::to_string(c) + " is invalid (need positive size, 1-4 channels)");
    data.resize(size_t(w) * size_t(h) * size_t(c) * BytesPerChannel(t));
  }

  size_t pixel_bytes() const { return size_t(channels) * BytesPerChannel(type); }
  size_t row_bytes() const { return size_t(width) * pixel_bytes(); }
  size_t byte_size() const { return data.size(); }
  bool empty() const { return data.empty(); }

  template <class T> T* ptr() { return reinterpret_cast<T*>(data.data()); }
  template <class T> const T* ptr() const { return reinterpret_cast<const T*>(data.data()); }
  template <class T> T& at(int x, int y, int c) { return ptr<T>()[(size_t(y) * width + x) * channels + c]; }
  template <class T> const T& at(int x, int y, int c) const { return ptr<T>()[(size_t(y) * width + x) * channels + c]; }

  // Channel value as float in the type's natural scale: U8 -> [0,255], U16 -> [0,65535], F32 as is.
  float get(int x, int y, int c) const {
    switch (type) {
      case PixelType::U8: return at<uint8_t>(x, y, c);
      case PixelType::U16: return at<uint16_t>(x, y, c);
      case PixelType::F32: return at<float>(x, y, c);
    }
    return 0.f;
  }
};

// A read-only, non-owning view of pixels in Image's layout (tightly packed, row-major,
// interleaved): for pixels that live elsewhere (a NumPy array, a mapped file), so they need not be
// copied into an Image first. The pixels must outlive every use of the view.
struct ImageView {
  int width = 0;
  int height = 0;
  int channels = 0;
  PixelType type = PixelType::U8;
  const std::byte* data = nullptr;  // width * height * pixel_bytes() bytes

  ImageView() = default;
  ImageView(const Image& im)  // NOLINT(google-explicit-constructor): an Image is a view of itself
      : width(im.width), height(im.height), channels(im.channels), type(im.type), data(im.data.data()) {}
  ImageView(int w, int h, int c, PixelType t, const std::byte* d) : width(w), height(h), channels(c), type(t), data(d) {
    if (w <= 0 || h <= 0 || c < 1 || c > 4)
      throw std::invalid_argument("image size " + std::to_string(w) + "x" + std::to_string(h) + "x" +
                                  std::to_string(c) + " is invalid (need positive size, 1-4 channels)");
  }

  size_t pixel_bytes() const { return size_t(channels) * BytesPerChannel(type); }
  size_t row_bytes() const { return size_t(width) * pixel_bytes(); }
  size_t byte_size() const { return size_t(height) * row_bytes(); }
  template <class T> const T* ptr() const { return reinterpret_cast<const T*>(data); }
};

}  // namespace vircam
