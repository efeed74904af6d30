// Camera files (engine/core/camera_file.h): the same bytes as YAML and as JSON. A camera that
// parses must also survive its own writer: vircam reads back what it writes.
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "engine/core/camera_file.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const Camera c = CameraFromYaml(text, "fuzz.yaml");
    try {
      CameraFromYaml(CameraToYaml(c), "written.yaml");
    } catch (const std::exception& e) {
      fuzz::Bug("CameraToYaml wrote what CameraFromYaml rejects", e);
    }
  } catch (const std::exception&) {
  }
  try {
    const Camera c = CameraFromJson(text, "fuzz.json");
    try {
      CameraFromJson(CameraToJson(c), "written.json");
    } catch (const std::exception& e) {
      fuzz::Bug("CameraToJson wrote what CameraFromJson rejects", e);
    }
  } catch (const std::exception&) {
  }
  return 0;
}
