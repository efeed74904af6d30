#pragma once
// Helpers shared by the unit, GPU and end-to-end tests.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/image.h"
#include "engine/core/mesh.h"

namespace vircam::testing {

std::filesystem::path SourceDir();    // the project root (compile definition VIRCAM_SOURCE_DIR)
std::filesystem::path VircamBinary(); // the built `vircam` command line (compile definition VIRCAM_BINARY)

// `count` bytes from a fixed-seed generator: the same seed gives the same bytes everywhere.
std::vector<std::byte> RandomBytes(size_t count, uint64_t seed);

// n separate triangles, their first vertex uniform in [-5, 5]^3 and the others within `size` of it
// on each axis (std::mt19937_64 from `seed`): a BVH test scene where rays both hit and miss.
Mesh RandomTriangleSoup(int n, uint64_t seed, float size);
// Writes `mesh` as a Wavefront OBJ (positions and triangles only), for the CLI's --scene.
void WriteObj(const std::filesystem::path& file, const Mesh& mesh);

// A fresh directory under /tmp (from mkdtemp), removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& rel) const { return path_ / rel; }

 private:
  std::filesystem::path path_;
};

// A whole file as bytes in a string ("" if it cannot be read), and the reverse (parent folders
// created, binary, not atomic: for writing test inputs).
std::string ReadTextFile(const std::filesystem::path& path);
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

// Runs `cmd` through /bin/sh (std::system) with stdout and stderr captured separately.
// exit_code is the command's exit status, or 128 + signal if a signal ended it (as the shell says).
// A Vulkan validation message that vircam printed (VircamCommand turns validation on) is a test
// failure, unless the test provokes them on purpose (`validation_messages_expected`); so is an
// AddressSanitizer, LeakSanitizer or UndefinedBehaviorSanitizer report (tools/sanitize.sh).
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
RunResult RunCommand(const std::string& cmd, bool validation_messages_expected = false);

// RunCommand of `cmd` with the file-size limit at 512 bytes (RLIMIT_FSIZE, through /bin/sh's
// `ulimit -f 1`, in POSIX's 512-byte blocks) and SIGXFSZ ignored, so that a write past it fails with
// EFBIG. The limit binds every write of `cmd`, to a captured stderr too, so its stdout and stderr
// come back through a pipe, both in `err`.
RunResult RunCommandUnderFileSizeLimit(const std::string& cmd);

// Runs `cmd` through /bin/sh (exec'ed in its own process group, its output discarded) and sends the
// group SIGKILL `kill_after_s` seconds after the start, unless it ended first. Returns true when the
// kill is what ended it (it landed mid-run), false when the command had already exited.
bool RunAndKillAfter(const std::string& cmd, double kill_after_s);

// Makes the folder `dir` and everything below it read-only for as long as it lives, in a way that
// holds for root too (CI runs as root, which ignores permission bits): as root `chattr -R +i`
// (immutable: no file can be created, renamed, removed or changed there), otherwise
// `chmod -R a-w`. It then checks that a file cannot be created in `dir`; where neither works
// (a file system without the immutable flag, no CAP_LINUX_IMMUTABLE) ok() is false and why() says
// so, for a GTEST_SKIP. The destructor undoes it, so that TempDir can remove the folder.
class ReadOnlyFolder {
 public:
  explicit ReadOnlyFolder(std::filesystem::path dir);
  ~ReadOnlyFolder();
  ReadOnlyFolder(const ReadOnlyFolder&) = delete;
  ReadOnlyFolder& operator=(const ReadOnlyFolder&) = delete;
  bool ok() const { return why_.empty(); }
  const std::string& why() const { return why_; }

 private:
  std::filesystem::path dir_;
  bool immutable_ = false;
  std::string why_;
};

// Single-quotes `s` for the shell, so paths with spaces or quotes survive RunCommand.
std::string ShellQuote(const std::string& s);

// The shell command that runs the built `vircam` with `args` (already quoted as needed), with the
// Khronos validation layer on (VIRCAM_VALIDATION=1, docs/cli.md): any message exits 3.
std::string VircamCommand(const std::string& args);

// Image comparisons on Image::get() values (each type's natural scale: U8 0..255, U16 0..65535,
// F32 as stored), over all pixels and channels. Both images must have the same width, height and
// channel count (std::invalid_argument otherwise); pixel types may differ.
// Psnr = 10 log10(peak^2 / MSE) in dB; +infinity for identical images.
double Psnr(const Image& a, const Image& b, double peak);
double MaxAbsDiff(const Image& a, const Image& b);

// Every non-directory entry below `dir` (recursive, hidden files included), as paths relative to
// `dir`, sorted: for checking that an operation left exactly the files it should and no temp or
// partial ones, e.g. EXPECT_EQ(ListFiles(d), std::vector<std::filesystem::path>{"a.png"}).
std::vector<std::filesystem::path> ListFiles(const std::filesystem::path& dir);

// Every file below `dir` (ListFiles) with its bytes, for comparing the outputs of two runs; in
// `vircam localize`'s .log files the five milliseconds columns (the sixth to the tenth) are
// masked, as they are measured times, not outputs of the inputs.
std::map<std::filesystem::path, std::string> FilesWithoutTimes(const std::filesystem::path& dir);

// A write failure that root cannot bypass (permissions can: CI runs as root). Runs `f` in a forked
// child whose files may not grow past `max_bytes` (RLIMIT_FSIZE; SIGXFSZ ignored, so a write past
// the limit fails with EFBIG instead of killing the child) and returns the what() of the
// std::exception `f` threw, or nullopt if it returned. The child's writes to the file system are
// visible to the caller afterwards. A child that dies, or runs past 60 s, is a test failure.
std::optional<std::string> ErrorUnderFileSizeLimit(size_t max_bytes, const std::function<void()>& f);

// The same with the child's address space limited (RLIMIT_AS) to what it has at the fork plus
// `extra_bytes`: a reader that allocated what a hostile header claims would fail with bad_alloc
// (a different message) instead of exhausting the machine.
std::optional<std::string> ErrorUnderMemoryLimit(size_t extra_bytes, const std::function<void()>& f);

// The bytes of a PNG whose IHDR claims width x height (RGB, 8 bits) with a valid CRC, followed by
// an IDAT holding an empty zlib stream and IEND: a hostile header that a reader must refuse from
// the header alone. `good_crc` false flips one bit of IHDR's CRC instead.
std::string PngClaimingSize(uint32_t width, uint32_t height, bool good_crc = true);

// A file name one byte longer than the file system under `dir` allows (NAME_MAX, from pathconf):
// creating it fails with ENAMETOOLONG, for root too.
std::string OverlongFileName(const std::filesystem::path& dir, const std::string& suffix);

}  // namespace vircam::testing
