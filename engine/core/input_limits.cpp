// Input limits (engine/core/input_limits.h).
#include "engine/core/input_limits.h"

#include <cerrno>
#include <cstdlib>
#include <stdexcept>

namespace vircam {
namespace {

uint64_t FromEnv(const char* name, uint64_t fallback) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') return fallback;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || v == 0 || *text == '-')
    throw std::invalid_argument(std::string(name) + "='" + text + "' is not a positive integer");
  return uint64_t(v);
}

}  // namespace

InputLimits CurrentInputLimits() {
  InputLimits limits;
  limits.max_image_pixels = FromEnv("VIRCAM_MAX_IMAGE_PIXELS", limits.max_image_pixels);
  limits.max_image_side = FromEnv("VIRCAM_MAX_IMAGE_SIDE", limits.max_image_side);
  limits.max_data_uri_bytes = FromEnv("VIRCAM_MAX_DATA_URI_BYTES", limits.max_data_uri_bytes);
  return limits;
}

std::string ImageSizeRefusal(int width, int height, const InputLimits& limits) {
  if (width <= 0 || height <= 0) return {};  // no pixels: the reader's own error says so
  if (uint64_t(width) > limits.max_image_side || uint64_t(height) > limits.max_image_side)
    return "claims " + std::to_string(width) + " x " + std::to_string(height) + " pixels, a side over the limit of " +
           std::to_string(limits.max_image_side) + " (VIRCAM_MAX_IMAGE_SIDE raises it)";
  // Both sides are below 2^31, so the product fits in 64 bits.
  const uint64_t pixels = uint64_t(width) * uint64_t(height);
  if (pixels <= limits.max_image_pixels) return {};
  return "claims " + std::to_string(width) + " x " + std::to_string(height) + " = " + std::to_string(pixels) +
         " pixels, over the limit of " + std::to_string(limits.max_image_pixels) +
         " (VIRCAM_MAX_IMAGE_PIXELS raises it)";
}

}  // namespace vircam
