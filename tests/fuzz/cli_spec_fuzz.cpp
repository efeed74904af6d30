// The command line's spec strings: the first byte picks the parser, the rest is the string.
//   camera specs equirect:WxH and cube:N[:dice]       (engine/core/camera_file.h, ResolveCamera)
//   --rotate / --quat / 3x3 rotation lists            (engine/core/rotation.h)
//   comma-separated number lists                      (engine/core/number_list.h)
//   --shard I/N                                       (host/jobs/shard.h)
//   --memory 2G                                       (host/stream/byte_size.h)
//   vircam eval's --thresholds m:deg,... and --k      (host/metrics/eval_args.h)
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/core/camera_file.h"
#include "engine/core/number_list.h"
#include "engine/core/rotation.h"
#include "host/jobs/shard.h"
#include "host/metrics/eval_args.h"
#include "host/stream/byte_size.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  fuzz::Try([&] {
    switch (data[0] % 10) {
      // Only the equirect / cube forms: any other spec is looked up as a file name.
      case 0: ResolveCamera("equirect:" + text); break;
      case 1: ResolveCamera("cube:" + text); break;
      case 2: ParseRotation(RotationForm::YawPitchRoll, text, "--rotate"); break;
      case 3: ParseRotation(RotationForm::Quaternion, text, "--quat"); break;
      case 4: ParseRotation(RotationForm::Matrix, text, "--matrix"); break;
      case 5: ParseNumberList(text, "list"); break;
      case 6: Shard::Parse(text); break;
      case 7: ParseByteSize(text); break;
      case 8: ParseThresholds(SplitCommas(text)); break;
      case 9: ParseKs(SplitCommas(text)); break;
    }
  });
  return 0;
}
