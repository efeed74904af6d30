// Images through OpenImageIO (host/io/image_io.h): the header probe, the decode and the JPEG
// end-of-image check. The first byte picks the extension, the rest is the file.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include <OpenImageIO/imageio.h>

#include "host/io/image_io.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  // Below the default (2^28): 2^25 pixels of 4 float channels are 512 MiB, so a header that
  // passes the check cannot make an allocation over libFuzzer's -malloc_limit_mb=2048.
  static const bool limit = ::setenv("VIRCAM_MAX_IMAGE_PIXELS", "33554432", 1) == 0;
  // Only the reader the extension names: when it fails OIIO otherwise tries every other reader
  // (DICOM's loads its whole dictionary each time), about 200 ms an input, so most of the
  // fuzzing would go to formats vircam does not name. The fallback itself is not fuzzed here.
  static const bool one_reader = OIIO::attribute("try_all_readers", 0);
  (void)limit;
  (void)one_reader;
  if (size == 0) return 0;
  static const char* const kExt[] = {".jpg", ".png", ".exr", ".tif", ".bmp"};
  const auto path = fuzz::WriteInput(data + 1, size - 1, kExt[data[0] % 5]);
  fuzz::Try([&] { ProbeImage(path); });
  fuzz::Try([&] { ReadImage(path); });
  return 0;
}
