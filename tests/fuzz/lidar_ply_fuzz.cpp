// Lidar scan files (host/lidar/lidar_ply.h): `vircam lidar`'s PLY. A scan that reads must survive
// its own writer, bit for bit.
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "host/lidar/lidar_ply.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  const auto path = fuzz::WriteInput(data, size, ".ply");
  fuzz::Try([&] {
    const LidarScan scan = ReadLidarPly(path);
    const auto again = fuzz::WriteInput(nullptr, 0, ".again.ply");
    WriteLidarPly(again, scan);
    const LidarScan back = ReadLidarPly(again);
    const auto same = [](const auto& a, const auto& b) {
      return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
    };
    fuzz::ReadsBack("WriteLidarPly wrote what ReadLidarPly reads differently", [&] {
      if (!same(scan.points, back.points) || !same(scan.time, back.time) || !same(scan.intensity, back.intensity) ||
          !same(scan.ring, back.ring))
        throw std::runtime_error("the scan read back differs");
    });
  });
  return 0;
}
