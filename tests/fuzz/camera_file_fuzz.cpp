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
  fuzz::Try([&] {
    const Camera c = CameraFromYaml(text, "fuzz.yaml");
    fuzz::ReadsBack("CameraToYaml wrote what CameraFromYaml rejects", [&] { CameraFromYaml(CameraToYaml(c), "written.yaml"); });
  });
  fuzz::Try([&] {
    const Camera c = CameraFromJson(text, "fuzz.json");
    fuzz::ReadsBack("CameraToJson wrote what CameraFromJson rejects", [&] { CameraFromJson(CameraToJson(c), "written.json"); });
  });
  return 0;
}
