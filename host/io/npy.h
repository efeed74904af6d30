#pragma once
// Reading NumPy's .npy files (format versions 1.0–3.0, as np.save writes them): a 2-D array, or
// 3-D with one channel, C order, little-endian float32 / float64 / uint16 / uint32 / int32,
// returned as a one-channel float32 image (width = the last axis of the two). Written here, small,
// as Debian ships no C++ reader. Errors (std::runtime_error) name the file and what was expected.
#include <filesystem>

#include "engine/core/image.h"

namespace vircam {

Image ReadNpyAsFloatImage(const std::filesystem::path& path);

}  // namespace vircam
