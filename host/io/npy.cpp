#include "host/io/npy.h"

#include <cstring>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <vector>

namespace vircam {

Image ReadNpyAsFloatImage(const std::filesystem::path& path) {
  const std::string where = path.string() + ": ";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(where + "cannot open");
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw std::runtime_error(where + "not a .npy file (no \\x93NUMPY magic)");
  const int major = static_cast<unsigned char>(magic[6]);
  size_t header_len = 0;
  if (major == 1) {
    unsigned char b[2];
    if (!in.read(reinterpret_cast<char*>(b), 2)) throw std::runtime_error(where + "truncated header");
    header_len = size_t(b[0]) | size_t(b[1]) << 8;
  } else if (major == 2 || major == 3) {
    unsigned char b[4];
    if (!in.read(reinterpret_cast<char*>(b), 4)) throw std::runtime_error(where + "truncated header");
    header_len = size_t(b[0]) | size_t(b[1]) << 8 | size_t(b[2]) << 16 | size_t(b[3]) << 24;
  } else {
    throw std::runtime_error(where + "npy format version " + std::to_string(major) + ", expected 1, 2 or 3");
  }
  if (header_len > 65536) throw std::runtime_error(where + "header of " + std::to_string(header_len) + " bytes, expected a small dict");
  std::string header(header_len, '\0');
  if (!in.read(header.data(), std::streamsize(header_len))) throw std::runtime_error(where + "truncated header");
  std::smatch m;
  if (!std::regex_search(header, m, std::regex("'descr'\\s*:\\s*'([^']*)'")))
    throw std::runtime_error(where + "header has no 'descr'");
  const std::string descr = m[1];
  if (std::regex_search(header, m, std::regex("'fortran_order'\\s*:\\s*True")))
    throw std::runtime_error(where + "Fortran-ordered array, expected C order (np.ascontiguousarray before np.save)");
  if (!std::regex_search(header, m, std::regex("'shape'\\s*:\\s*\\(([^)]*)\\)"))) throw std::runtime_error(where + "header has no 'shape'");
  std::vector<size_t> shape;
  const std::string dims = m[1];
  const std::regex number("[0-9]+");
  for (std::sregex_iterator it(dims.begin(), dims.end(), number), end; it != end; ++it) shape.push_back(std::stoul(it->str()));
  if (!(shape.size() == 2 || (shape.size() == 3 && shape[2] == 1)) || shape[0] == 0 || shape[1] == 0 || shape[0] > 1u << 16 ||
      shape[1] > 1u << 16)
    throw std::runtime_error(where + "shape (" + dims + "), expected (height, width) or (height, width, 1)");
  size_t item = 0;
  if (descr == "<f4" || descr == "<u4" || descr == "<i4") item = 4;
  else if (descr == "<f8") item = 8;
  else if (descr == "<u2") item = 2;
  else throw std::runtime_error(where + "dtype " + descr + ", expected <f4, <f8, <u2, <u4 or <i4 (little-endian)");
  const size_t h = shape[0], w = shape[1], n = w * h;
  std::vector<char> raw(n * item);
  if (!in.read(raw.data(), std::streamsize(raw.size())))
    throw std::runtime_error(where + "truncated data: expected " + std::to_string(raw.size()) + " bytes for (" + dims + ") " + descr);
  Image out(int(w), int(h), 1, PixelType::F32);
  for (size_t i = 0; i < n; ++i) {
    const char* p = raw.data() + i * item;
    float v = 0;
    if (descr == "<f4") std::memcpy(&v, p, 4);
    else if (descr == "<f8") { double d; std::memcpy(&d, p, 8); v = float(d); }
    else if (descr == "<u2") { uint16_t u; std::memcpy(&u, p, 2); v = float(u); }
    else if (descr == "<u4") { uint32_t u; std::memcpy(&u, p, 4); v = float(u); }
    else { int32_t u; std::memcpy(&u, p, 4); v = float(u); }
    out.at<float>(int(i % w), int(i / w), 0) = v;
  }
  return out;
}

}  // namespace vircam
