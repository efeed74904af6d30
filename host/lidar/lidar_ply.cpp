// The scan files of a simulated lidar run (host/lidar/lidar_ply.h).
#include "host/lidar/lidar_ply.h"

#include <bit>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

#include "host/io/atomic_file.h"

namespace vircam {

namespace fs = std::filesystem;

namespace {

constexpr char kPlyProperties[] =
    "property float x\nproperty float y\nproperty float z\nproperty float time\nproperty float intensity\n"
    "property ushort ring\n";
constexpr size_t kVertexBytes = 5 * 4 + 2;

}  // namespace

void WriteLidarPly(const fs::path& path, const LidarScan& scan) {
  const size_t n = scan.size();
  if (scan.time.size() != n || scan.intensity.size() != n || scan.ring.size() != n)
    throw std::invalid_argument("lidar: a scan's arrays differ in length");
  std::string bytes = "ply\nformat binary_little_endian 1.0\ncomment vircam lidar scan (docs/ground_truth.md)\nelement vertex " +
                      std::to_string(n) + "\n" + kPlyProperties + "end_header\n";
  const size_t at = bytes.size();
  bytes.resize(at + n * kVertexBytes);
  char* p = bytes.data() + at;
  static_assert(std::endian::native == std::endian::little, "the PLY is written as the machine's floats");
  for (size_t i = 0; i < n; ++i, p += kVertexBytes) {
    const float f[5] = {scan.points[i].x(), scan.points[i].y(), scan.points[i].z(), scan.time[i], scan.intensity[i]};
    std::memcpy(p, f, 20);
    std::memcpy(p + 20, &scan.ring[i], 2);
  }
  WriteFileAtomic(path, std::as_bytes(std::span(bytes)));
}

LidarScan ReadLidarPly(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  const auto fail = [&](const std::string& why) -> LidarScan { throw std::runtime_error(path.string() + ": " + why); };
  std::string header, line;
  size_t n = 0;
  bool have_count = false;
  while (std::getline(in, line)) {
    if (line == "end_header") break;
    if (line.rfind("comment", 0) == 0) continue;
    if (line.rfind("element vertex ", 0) == 0) {
      try {
        n = std::stoull(line.substr(15));
      } catch (const std::exception&) {
        return fail("bad vertex count");
      }
      have_count = true;
      continue;
    }
    header += line + "\n";
  }
  if (line != "end_header" || !have_count) return fail("not a PLY header");
  if (header != std::string("ply\nformat binary_little_endian 1.0\n") + kPlyProperties)
    return fail("not a vircam lidar scan (binary_little_endian; x y z time intensity as float, ring as ushort)");
  // The body must be exactly the vertices: checked against the file's size before allocating, so
  // a header that claims more than the file holds cannot ask for memory.
  const std::streamoff at = in.tellg();
  in.seekg(0, std::ios::end);
  const uint64_t body = uint64_t(in.tellg() - at);
  in.seekg(at);
  if (n > body / kVertexBytes) return fail("truncated: " + std::to_string(n) + " vertices claimed, " + std::to_string(body / kVertexBytes) + " present");
  if (body != n * kVertexBytes) return fail(std::to_string(body - n * kVertexBytes) + " bytes after the " + std::to_string(n) + " vertices");
  std::string bytes(n * kVertexBytes, '\0');
  if (n > 0 && !in.read(bytes.data(), std::streamsize(bytes.size()))) return fail("cannot read the vertices");
  LidarScan s;
  s.points.resize(n), s.time.resize(n), s.intensity.resize(n), s.ring.resize(n);
  for (size_t i = 0; i < n; ++i) {
    float f[5];
    std::memcpy(f, bytes.data() + i * kVertexBytes, 20);
    s.points[i] = {f[0], f[1], f[2]};
    s.time[i] = f[3];
    s.intensity[i] = f[4];
    std::memcpy(&s.ring[i], bytes.data() + i * kVertexBytes + 20, 2);
  }
  return s;
}

}  // namespace vircam
