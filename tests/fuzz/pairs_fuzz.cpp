// hloc retrieval pairs files (host/dataset/pairs.h). A list that parses must survive its writer.
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "host/dataset/pairs.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::Try([&] {
    const RetrievalPairs pairs = PairsFromText(text, "fuzz");
    fuzz::ReadsBack("PairsToText wrote what PairsFromText rejects", [&] { PairsFromText(PairsToText(pairs), "written"); });
  });
  return 0;
}
