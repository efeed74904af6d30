#pragma once
// Shared by the harnesses in tests/fuzz (README.md there): the readers that take a path get the
// fuzz input through a file in a private temporary folder, named with the extension that picks
// the reader.
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace vircam::fuzz {

// One folder per process (libFuzzer's -fork / -jobs workers each get their own), removed at exit.
inline const std::filesystem::path& TempDir() {
  static const std::filesystem::path dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::string templ = std::string(base && *base ? base : "/tmp") + "/vircam_fuzz_XXXXXX";
    if (!::mkdtemp(templ.data())) throw std::runtime_error("mkdtemp failed");
    static struct Remover {
      std::filesystem::path p;
      ~Remover() {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    } remover{templ};
    return std::filesystem::path(templ);
  }();
  return dir;
}

// Writes `data` to TempDir()/input<ext> and returns the path.
inline std::filesystem::path WriteInput(const uint8_t* data, size_t size, std::string_view ext) {
  const std::filesystem::path p = TempDir() / ("input" + std::string(ext));
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return p;
}

// Runs `parse`; an exception is the parser rejecting the input, which is fine.
template <class F>
void Try(F&& parse) {
  try {
    parse();
  } catch (const std::exception&) {
  }
}

// Runs `read_back` on what vircam wrote from an input it accepted: an exception there is a bug
// (vircam writes something it cannot read back), so it aborts and libFuzzer keeps the input.
template <class F>
void ReadsBack(const char* what, F&& read_back) {
  try {
    read_back();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vircam fuzz: %s: %s\n", what, e.what());
    std::abort();
  }
}

// Reads a structure out of the input bytes, front to back, zeros once they run out (the part of
// libFuzzer's FuzzedDataProvider the harnesses need; that header is not in a gcc build).
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint64_t Integer(uint64_t lo, uint64_t hi) {  // in [lo, hi]
    uint64_t v = 0;
    for (uint64_t range = hi - lo; range; range >>= 8) v = (v << 8) | Byte();
    return hi - lo == UINT64_MAX ? v : lo + v % (hi - lo + 1);
  }
  bool Bool() { return Byte() & 1; }
  std::string String(size_t max_size) {
    const size_t n = std::min<size_t>(Integer(0, max_size), size_ - pos_);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  void Fill(std::vector<uint8_t>& out) {
    const size_t n = std::min(out.size(), size_ - pos_);
    std::memcpy(out.data(), data_ + pos_, n);
    pos_ += n;
  }

 private:
  uint8_t Byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

}  // namespace vircam::fuzz
