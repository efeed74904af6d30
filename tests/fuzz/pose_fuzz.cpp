// Pose files (host/dataset/pose.h): 360Loc's camera_pose.json and pose txt, hloc's poses / results.
// The first byte picks the format; a list that parses must survive its own writer.
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  if (size == 0) return 0;
  const PoseFormat format = PoseFormat(data[0] % 3);
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  fuzz::Try([&] {
    const PoseList poses = PosesFromText(text, format, "fuzz");
    fuzz::ReadsBack("PosesToText wrote what PosesFromText rejects", [&] { PosesFromText(PosesToText(poses, format), format, "written"); });
  });
  // The sequence folder names of a 360Loc scene (query_360/, query_pinhole/, ...).
  ParseLoc360SequenceName(text.substr(0, text.find('\n')));
  return 0;
}
