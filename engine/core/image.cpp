#include "engine/core/image.h"

namespace vircam {
const char* PixelTypeName(PixelType t) {
  switch (t) {
    case PixelType::U8: return "uint8";
    case PixelType::U16: return "uint16";
    case PixelType::F32: return "float32";
  }
  return "?";
}
}  // namespace vircam
