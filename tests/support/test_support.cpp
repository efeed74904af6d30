#include "tests/support/test_support.h"

#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <thread>

#include <gtest/gtest.h>

namespace vircam::testing {

std::filesystem::path SourceDir() { return VIRCAM_SOURCE_DIR; }
std::filesystem::path VircamBinary() { return VIRCAM_BINARY; }

Mesh RandomTriangleSoup(int n, uint64_t seed, float size) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> c(-5, 5), e(-size, size);
  Mesh m;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f base(c(rng), c(rng), c(rng));
    for (int k = 0; k < 3; ++k) m.positions.push_back(base + Eigen::Vector3f(e(rng), e(rng), e(rng)));
    m.triangles.push_back({uint32_t(3 * i), uint32_t(3 * i + 1), uint32_t(3 * i + 2)});
  }
  return m;
}

void WriteObj(const std::filesystem::path& file, const Mesh& mesh) {
  std::string obj = "# vircam test mesh\n";
  for (const auto& p : mesh.positions) obj += "v " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  for (const auto& t : mesh.triangles)
    obj += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  WriteTextFile(file, obj);
}

std::vector<std::byte> RandomBytes(size_t count, uint64_t seed) {
  // splitmix64: tiny, and unlike std::uniform_int_distribution the same on every standard library.
  std::vector<std::byte> bytes(count);
  uint64_t state = seed;
  for (size_t i = 0; i < count; i += 8) {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    for (size_t j = 0; j < 8 && i + j < count; ++j) bytes[i + j] = std::byte(z >> (8 * j));
  }
  return bytes;
}

TempDir::TempDir() {
  std::string templ = "/tmp/vircam_test_XXXXXX";
  if (!::mkdtemp(templ.data())) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
  path_ = templ;
}

TempDir::~TempDir() {
  std::error_code ec;  // never throw from a destructor; a leftover /tmp dir is harmless
  std::filesystem::remove_all(path_, ec);
}

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

RunResult RunCommand(const std::string& cmd, bool validation_messages_expected) {
  TempDir dir;
  const std::filesystem::path out = dir / "stdout", err = dir / "stderr";
  // A subshell, so redirections inside cmd and `a; b` sequences are captured whole.
  const std::string full = "( " + cmd + "\n) >" + ShellQuote(out.string()) + " 2>" + ShellQuote(err.string());
  const int status = std::system(full.c_str());
  RunResult r;
  if (status == -1) throw std::runtime_error("RunCommand: cannot start a shell: " + std::string(std::strerror(errno)));
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
  r.out = ReadTextFile(out);
  r.err = ReadTextFile(err);
  if (!validation_messages_expected && r.err.find("vircam: Vulkan validation: ") != std::string::npos)
    ADD_FAILURE() << "Vulkan validation messages from: " << cmd << "\n" << r.err;
  // Under tools/sanitize.sh a report ends the command with exit 1, which a test that expects a
  // failure would take for vircam's own: the report itself fails the test.
  for (const char* report : {"ERROR: AddressSanitizer", "ERROR: LeakSanitizer", ": runtime error: "})
    if (r.err.find(report) != std::string::npos || r.out.find(report) != std::string::npos)
      ADD_FAILURE() << "a sanitizer report (" << report << ") from: " << cmd << "\n" << r.err;
  return r;
}

RunResult RunCommandUnderFileSizeLimit(const std::string& cmd) {
  TempDir dir;
  const std::string rc = ShellQuote((dir / "rc").string());
  return RunCommand("trap '' XFSZ; { ulimit -f 1 && " + cmd + " 2>&1; echo $? >" + rc + "; } | cat >&2; exit $(cat " + rc + ")");
}

bool RunAndKillAfter(const std::string& cmd, double kill_after_s) {
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("RunAndKillAfter: fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    ::setpgid(0, 0);  // so that the kill reaches whatever the command started too
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here, so that the group exists before a kill that comes very early
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(kill_after_s);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ::kill(-pid, SIGKILL);
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

ReadOnlyFolder::ReadOnlyFolder(std::filesystem::path dir) : dir_(std::move(dir)) {
  immutable_ = ::geteuid() == 0;
  const std::string q = ShellQuote(dir_.string());
  const std::string cmd = immutable_ ? "chattr -R +i " + q + " 2>&1" : "chmod -R a-w " + q + " 2>&1";
  const RunResult r = RunCommand(cmd);
  if (r.exit_code != 0) {
    why_ = "`" + cmd + "` failed (" + r.out + r.err + "): no way to make a folder read-only for this user here";
    return;
  }
  const std::filesystem::path probe = dir_ / ".read_only_probe";
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd >= 0) {
    ::close(fd);
    ::unlink(probe.c_str());
    why_ = "a file could still be created in " + dir_.string() + " after `" + cmd + "`";
  }
}

ReadOnlyFolder::~ReadOnlyFolder() {
  const std::string q = ShellQuote(dir_.string());
  RunCommand(immutable_ ? "chattr -R -i " + q + " 2>&1" : "chmod -R u+w " + q + " 2>&1");
}

namespace {
void CheckSameShape(const Image& a, const Image& b, const char* what) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels) {
    std::ostringstream m;
    m << what << ": images differ in shape: " << a.width << "x" << a.height << "x" << a.channels << " vs "
      << b.width << "x" << b.height << "x" << b.channels;
    throw std::invalid_argument(m.str());
  }
}
}  // namespace

double Psnr(const Image& a, const Image& b, double peak) {
  CheckSameShape(a, b, "Psnr");
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int c = 0; c < a.channels; ++c, ++n) {
        const double d = double(a.get(x, y, c)) - double(b.get(x, y, c));
        sum += d * d;
      }
  if (n == 0 || sum == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(peak * peak / (sum / double(n)));
}

double MaxAbsDiff(const Image& a, const Image& b) {
  CheckSameShape(a, b, "MaxAbsDiff");
  double m = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int c = 0; c < a.channels; ++c) {
        const double d = std::abs(double(a.get(x, y, c)) - double(b.get(x, y, c)));
        if (std::isnan(d)) return d;  // a NaN cannot pass a tolerance, so report it as one
        m = std::max(m, d);
      }
  return m;
}

std::vector<std::filesystem::path> ListFiles(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (!e.is_directory()) files.push_back(e.path().lexically_relative(dir));
  std::sort(files.begin(), files.end());
  return files;
}

std::map<std::filesystem::path, std::string> FilesWithoutTimes(const std::filesystem::path& dir) {
  std::map<std::filesystem::path, std::string> files;
  for (const std::filesystem::path& f : ListFiles(dir)) {
    std::string bytes = ReadTextFile(dir / f);
    if (f.extension() == ".log") {
      std::stringstream in(bytes), out;
      for (std::string line; std::getline(in, line);) {
        std::stringstream words(line);
        std::vector<std::string> w;
        for (std::string x; words >> x;) w.push_back(x);
        if (!line.empty() && line[0] != '#' && w.size() >= 11)
          for (size_t k = 5; k < 10; ++k) w[k] = "<ms>";
        for (size_t i = 0; i < w.size(); ++i) out << (i ? " " : "") << w[i];
        out << "\n";
      }
      bytes = out.str();
    }
    files[f] = bytes;
  }
  return files;
}

namespace {

// Runs f in a forked child after `limit` (which returns false if it could not set the limit): what
// ErrorUnderFileSizeLimit and ErrorUnderMemoryLimit share.
std::optional<std::string> ErrorInChild(const char* who, const std::function<bool()>& limit,
                                        const std::function<void()>& f) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string(who) + ": pipe: " + std::string(std::strerror(errno)));
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string(who) + ": fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {  // the child: report through the pipe and _exit, never return into the test runner
    ::close(fds[0]);
    ::alarm(60);
    if (!limit()) ::_exit(3);
    std::string message;
    int code = 1;  // f returned
    try {
      f();
    } catch (const std::exception& e) {
      message = e.what();
      code = 0;
    } catch (...) {
      code = 2;
    }
    for (size_t done = 0; done < message.size();) {
      const ssize_t n = ::write(fds[1], message.data() + done, message.size() - done);
      if (n <= 0) ::_exit(4);
      done += size_t(n);
    }
    ::_exit(code);
  }
  ::close(fds[1]);
  std::string message;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    message.append(buf, size_t(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) {
    ADD_FAILURE() << who << ": the child died of signal " << WTERMSIG(status);
    return std::string{};
  }
  switch (WEXITSTATUS(status)) {
    case 0: return message;
    case 1: return std::nullopt;
    case 2: ADD_FAILURE() << who << ": the child threw something that is not a std::exception"; break;
    default: ADD_FAILURE() << who << ": the child failed with exit status " << WEXITSTATUS(status);
  }
  return std::string{};
}

}  // namespace

std::optional<std::string> ErrorUnderFileSizeLimit(size_t max_bytes, const std::function<void()>& f) {
  return ErrorInChild("ErrorUnderFileSizeLimit", [&] {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{rlim_t(max_bytes), rlim_t(max_bytes)};
    return ::setrlimit(RLIMIT_FSIZE, &limit) == 0;
  }, f);
}

std::optional<std::string> ErrorUnderMemoryLimit(size_t extra_bytes, const std::function<void()>& f) {
  return ErrorInChild("ErrorUnderMemoryLimit", [&] {
    size_t pages = 0;  // the address space the child starts with: /proc/self/statm's first field
    std::ifstream("/proc/self/statm") >> pages;
    if (pages == 0) return false;
    const rlim_t max = rlim_t(pages) * rlim_t(::sysconf(_SC_PAGESIZE)) + rlim_t(extra_bytes);
    const rlimit limit{max, max};
    return ::setrlimit(RLIMIT_AS, &limit) == 0;
  }, f);
}

std::string PngClaimingSize(uint32_t width, uint32_t height, bool good_crc) {
  auto crc32 = [](const std::string& bytes) {  // PNG's CRC (ISO 3309), bit by bit
    uint32_t c = 0xffffffffu;
    for (unsigned char b : bytes) {
      c ^= b;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
  };
  auto be32 = [](uint32_t v) {
    return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  };
  auto chunk = [&](const std::string& type, const std::string& data, bool good) {
    const uint32_t crc = crc32(type + data) ^ (good ? 0u : 1u);
    return be32(uint32_t(data.size())) + type + data + be32(crc);
  };
  const std::string ihdr = be32(width) + be32(height) + std::string{8, 2, 0, 0, 0};  // 8 bits, RGB
  const std::string empty_zlib{0x78, 0x01, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01};
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr, good_crc) + chunk("IDAT", empty_zlib, true) +
         chunk("IEND", "", true);
}

std::string OverlongFileName(const std::filesystem::path& dir, const std::string& suffix) {
  const long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  const size_t n = size_t(name_max > 0 ? name_max : 255) + 1;
  return std::string(n > suffix.size() ? n - suffix.size() : 0, 'n') + suffix;
}

std::string VircamCommand(const std::string& args) {
  // Through env, so that it composes with `exec` and other prefixes as a plain command does.
  return "env VIRCAM_VALIDATION=1 " + ShellQuote(VircamBinary().string()) + " " + args;
}

}  // namespace vircam::testing
