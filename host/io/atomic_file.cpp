#include "host/io/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

namespace vircam {
namespace {

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what, int err) {
  throw std::runtime_error(path.string() + ": " + what + ": " + std::strerror(err));
}

std::string RandomHex() {
  // random_device may be a slow syscall, but one per output is nothing next to the write.
  std::random_device rd;
  const uint64_t r = (uint64_t(rd()) << 32) ^ rd();
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(r));
  return buf;
}

// fsync through a fresh descriptor: the writer (OIIO, a stream) may have used its own and closed it;
// on Linux fsync flushes the file's data whatever descriptor asks.
void FsyncPath(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) Fail(path, "cannot open for fsync", errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) Fail(path, "cannot fsync", err);
}

}  // namespace

AtomicOutput::AtomicOutput(std::filesystem::path path) : path_(std::move(path)) {
  if (!path_.has_filename()) throw std::runtime_error(path_.string() + ": output path has no file name");
  const std::filesystem::path dir = path_.has_parent_path() ? path_.parent_path() : ".";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(path_.string() + ": cannot create directory " + dir.string() + ": " + ec.message());

  const std::string name = path_.filename().string();
  const std::string prefix = "." + name + ".tmp." + std::to_string(::getpid()) + ".";
  // O_EXCL reserves the name, so two writers of the same output never share a temp file; retry the
  // (astronomically unlikely) collision a few times.
  for (int attempt = 0;; ++attempt) {
    std::filesystem::path temp = dir / (prefix + RandomHex() + path_.extension().string());
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      temp_path_ = std::move(temp);
      return;
    }
    if (errno != EEXIST || attempt >= 8) Fail(path_, "cannot create temp file " + temp.string(), errno);
  }
}

AtomicOutput::~AtomicOutput() { Discard(); }

AtomicOutput::AtomicOutput(AtomicOutput&& other) noexcept
    : path_(std::move(other.path_)),
      temp_path_(std::exchange(other.temp_path_, {})),
      committed_(std::exchange(other.committed_, true)) {}

AtomicOutput& AtomicOutput::operator=(AtomicOutput&& other) noexcept {
  if (this != &other) {
    Discard();
    path_ = std::move(other.path_);
    temp_path_ = std::exchange(other.temp_path_, {});
    committed_ = std::exchange(other.committed_, true);
  }
  return *this;
}

void AtomicOutput::Discard() noexcept {
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());  // best effort; nothing to report to
  temp_path_.clear();
}

void AtomicOutput::commit() {
  if (committed_ || temp_path_.empty()) throw std::logic_error(path_.string() + ": AtomicOutput committed twice");
  FsyncPath(temp_path_, O_RDONLY);
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0)
    Fail(path_, "cannot rename " + temp_path_.string() + " over it", errno);
  committed_ = true;
  // The directory entry is durable only once the directory is synced. The file is already in
  // place, so a failure here (some filesystems refuse fsync on directories) is not reported.
  const std::filesystem::path dir = path_.has_parent_path() ? path_.parent_path() : ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

void WriteFileAtomic(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  AtomicOutput out(path);
  const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) Fail(out.temp_path(), "cannot open for writing", errno);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      Fail(path, "cannot write", err);  // e.g. ENOSPC; the destructor removes the temp file
    }
    done += size_t(n);
  }
  // close() can report a deferred write error (NFS, quota), so it is checked too.
  if (::close(fd) != 0) Fail(path, "cannot write", errno);
  out.commit();
}

size_t RemoveStaleTemps(const std::vector<std::filesystem::path>& outputs) {
  std::map<std::filesystem::path, std::set<std::string>> names_by_dir;
  for (const auto& o : outputs)
    names_by_dir[o.has_parent_path() ? o.parent_path() : "."].insert(o.filename().string());
  size_t removed = 0;
  for (const auto& [dir, names] : names_by_dir) {
    std::error_code ec;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string f = it->path().filename().string();
      const size_t mark = f.find(".tmp.");
      if (f.size() < 2 || f[0] != '.' || mark == std::string::npos) continue;
      // `.<name>.tmp.<pid>.<random><ext>`: <name> may itself contain ".tmp.", so try each split.
      for (size_t at = mark; at != std::string::npos; at = f.find(".tmp.", at + 1)) {
        if (!names.count(f.substr(1, at - 1))) continue;
        const size_t pid_end = f.find('.', at + 5);
        if (pid_end == std::string::npos) break;
        const std::string pid_text = f.substr(at + 5, pid_end - at - 5);
        if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) break;
        const long pid = std::stol(pid_text);
        const bool alive = pid == long(::getpid()) || ::kill(pid_t(pid), 0) == 0 || errno == EPERM;
        if (!alive && ::unlink(it->path().c_str()) == 0) removed++;
        break;
      }
    }
  }
  return removed;
}

}  // namespace vircam
