#pragma once
// Atomic outputs: the "nothing lost" rule (docs/architecture.md). An output is written to a temp file in the
// destination's directory and renamed over the destination only after the write succeeded and the
// file was fsync'ed, so a reader sees either the old file whole or the new file whole, and a crash
// or an error never leaves a half-written file under the real name.
//
// Temp names are `.<name>.tmp.<pid>.<random><ext>` beside the destination, e.g. `a.png` is written
// as `.a.png.tmp.4711.9f0c2a1b3d4e5f60.png`: hidden (leading dot) and marked `.tmp.`, so no dataset
// scan mistakes it for output, and ending in the real extension for tools that pick the format from
// the name. The random part is not an output, so it does not take a seed (docs/conventions.md, randomness).
//
// rename(2) replaces the destination itself: if the destination is a symlink, the link is replaced
// by a regular file (the link's target is left alone). The new file gets the usual permissions
// (0666 minus umask), not those of the file it replaces.
#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

namespace vircam {

// RAII owner of one pending output. Typical use:
//   AtomicOutput out(path);          // creates parent directories and an empty temp file
//   write everything to out.temp_path();
//   out.commit();                    // fsync + rename over path; only now does path change
// If commit() is never reached (an exception, an early return), the destructor removes the temp
// file. Errors throw std::runtime_error naming the file and the reason (strerror).
class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path path);
  ~AtomicOutput();  // removes the temp file unless committed; never throws

  AtomicOutput(AtomicOutput&& other) noexcept;
  AtomicOutput& operator=(AtomicOutput&& other) noexcept;
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temp_path() const { return temp_path_; }
  bool committed() const { return committed_; }

  // fsyncs the temp file, renames it over path(), then fsyncs the directory so the rename itself
  // survives a crash. Throws if called twice or if the fsync or rename fails (the temp file is
  // then still removed by the destructor, and path() is unchanged).
  void commit();

 private:
  void Discard() noexcept;

  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// Writes `bytes` to `path` atomically (via AtomicOutput), creating parent directories.
void WriteFileAtomic(const std::filesystem::path& path, std::span<const std::byte> bytes);

// Removes the temp files that a killed writer of any of `outputs` left behind: `.<name>.tmp.<pid>.*`
// beside an output, whose writer process <pid> no longer runs on this machine. Temps of other
// outputs (another shard's, in the same folder) and of live writers are left alone. Returns the
// number removed; never throws (a file that cannot be listed or removed is left).
size_t RemoveStaleTemps(const std::vector<std::filesystem::path>& outputs);

}  // namespace vircam
