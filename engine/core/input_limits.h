#pragma once
// Limits on what an input file may make vircam allocate, checked from the file's header or text
// before anything is allocated for it (docs/formats.md, "Untrusted files"): an image whose header
// claims 100000 x 100000 pixels, or a glTF data: URI of gigabytes, is refused with a reason rather
// than exhausting memory. The defaults hold every real input (360Loc's 6144 x 3072 panoramas, a
// 16384 x 8192 one) with room to spare; a user raises them with the environment variables
//   VIRCAM_MAX_IMAGE_PIXELS     width x height of one image or texture   default 2^28 (16384 x 16384)
//   VIRCAM_MAX_IMAGE_SIDE       width or height of one image or texture   default 2^18 (262144)
//   VIRCAM_MAX_DATA_URI_BYTES   length of one glTF data: URI              default 2^28 (256 MiB)
// (a positive integer; read at each use, so the CLI, the Python module and an embedding
// application all honour them). The side limit is there because OpenImageIO reads in chunks of
// 256 scanlines: a 4.4-million-pixel-wide BMP of 6 rows, under the pixel limit, made it allocate
// 3.4 GB (found by tests/fuzz/image_fuzz.cpp); at 2^18 a chunk of 16-byte pixels is 1 GiB at most.
#include <cstdint>
#include <string>

namespace vircam {

struct InputLimits {
  uint64_t max_image_pixels = uint64_t(1) << 28;
  uint64_t max_image_side = uint64_t(1) << 18;
  uint64_t max_data_uri_bytes = uint64_t(1) << 28;
};

// The defaults with the environment's overrides. Throws std::invalid_argument naming the variable
// for a value that is not a positive integer.
InputLimits CurrentInputLimits();

// Empty if a width x height image fits the limits, else the reason ("claims 100000 x 100000 =
// 10000000000 pixels, over the limit of ... (VIRCAM_MAX_IMAGE_PIXELS raises it)"; "claims
// 4456456 x 6 pixels, a side over the limit of 262144 (VIRCAM_MAX_IMAGE_SIDE raises it)").
std::string ImageSizeRefusal(int width, int height, const InputLimits& limits);

}  // namespace vircam
