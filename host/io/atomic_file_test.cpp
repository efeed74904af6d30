#include "host/io/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::ListFiles;
using testing::TempDir;
using Files = std::vector<std::filesystem::path>;

std::span<const std::byte> Bytes(const std::string& s) { return std::as_bytes(std::span(s.data(), s.size())); }

// A pid that ran and has exited (and been reaped), so no process has it now (barring reuse within
// microseconds).
long DeadPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return long(pid);
}

TEST(AtomicFile, RemoveStaleTempsRemovesOnlyDeadWritersTempsOfTheOutputsGiven) {
  TempDir dir;
  const std::string dead = std::to_string(DeadPid()), self = std::to_string(::getpid());
  const Files made = {
      ".a.jpg.tmp." + dead + ".0123456789abcdef.jpg",     // a killed writer of a.jpg: removed
      ".a.jpg.tmp." + self + ".0123456789abcdef.jpg",     // this (live) process's: kept
      ".b.jpg.tmp." + dead + ".0123456789abcdef.jpg",     // b.jpg is not an output of this run: kept
      ".x.tmp.y.png.tmp." + dead + ".0123456789abcdef.png",  // an output whose name contains .tmp.: removed
      "a.jpg",                                             // the output itself: kept
  };
  for (const auto& f : made) testing::WriteTextFile(dir / f, "x");
  EXPECT_EQ(RemoveStaleTemps({dir / "a.jpg", dir / "x.tmp.y.png", dir / "missing/c.jpg"}), 2u);
  EXPECT_EQ(ListFiles(dir.path()), (Files{made[1], made[2], "a.jpg"}));
}

TEST(AtomicFile, WriteFileAtomicCreatesParentsAndLeavesOnlyTheFile) {
  TempDir dir;
  const std::string content("hello\0world", 11);  // binary-safe: the NUL is kept
  WriteFileAtomic(dir / "a/b/c.bin", Bytes(content));
  EXPECT_EQ(testing::ReadTextFile(dir / "a/b/c.bin"), content);
  EXPECT_EQ(ListFiles(dir.path()), Files{"a/b/c.bin"});
}

TEST(AtomicFile, OverwriteReplacesTheWholeFile) {
  TempDir dir;
  WriteFileAtomic(dir / "f.txt", Bytes(std::string(1000, 'x')));
  WriteFileAtomic(dir / "f.txt", Bytes("short"));
  EXPECT_EQ(testing::ReadTextFile(dir / "f.txt"), "short");  // no tail of the old content
  EXPECT_EQ(ListFiles(dir.path()), Files{"f.txt"});
}

TEST(AtomicFile, EmptyContentGivesAnEmptyFile) {
  TempDir dir;
  WriteFileAtomic(dir / "empty", {});
  EXPECT_TRUE(std::filesystem::exists(dir / "empty"));
  EXPECT_EQ(std::filesystem::file_size(dir / "empty"), 0u);
}

TEST(AtomicOutput, TempIsHiddenBesideTheDestinationAndKeepsTheExtension) {
  TempDir dir;
  AtomicOutput out(dir / "sub/img.png");
  const std::filesystem::path temp = out.temp_path();
  EXPECT_EQ(temp.parent_path(), dir / "sub");
  const std::string name = temp.filename().string();
  const std::string prefix = ".img.png.tmp." + std::to_string(::getpid()) + ".";
  EXPECT_EQ(name.rfind(prefix, 0), 0u) << name;
  EXPECT_EQ(temp.extension(), ".png") << name;
  EXPECT_GT(name.size(), prefix.size() + 4) << "a random part follows the pid: " << name;
  EXPECT_TRUE(std::filesystem::exists(temp));  // reserved with O_EXCL at construction
  EXPECT_FALSE(std::filesystem::exists(dir / "sub/img.png"));
}

TEST(AtomicOutput, DestructorRemovesTheTempWhenNotCommitted) {
  TempDir dir;
  std::filesystem::path temp;
  {
    AtomicOutput out(dir / "x.exr");
    temp = out.temp_path();
    testing::WriteTextFile(temp, "partial data");
    EXPECT_TRUE(std::filesystem::exists(temp));
  }
  EXPECT_FALSE(std::filesystem::exists(temp));
  EXPECT_EQ(ListFiles(dir.path()), Files{});
}

TEST(AtomicOutput, ExceptionBeforeCommitLeavesTheOldFileAndNoTemp) {
  TempDir dir;
  testing::WriteTextFile(dir / "keep.txt", "old");
  try {
    AtomicOutput out(dir / "keep.txt");
    testing::WriteTextFile(out.temp_path(), "new but incomplete");
    throw std::runtime_error("encoder failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(testing::ReadTextFile(dir / "keep.txt"), "old");
  EXPECT_EQ(ListFiles(dir.path()), Files{"keep.txt"});
}

TEST(AtomicOutput, CommitRenamesOverTheDestination) {
  TempDir dir;
  testing::WriteTextFile(dir / "f.txt", "old content that is longer");
  AtomicOutput out(dir / "f.txt");
  testing::WriteTextFile(out.temp_path(), "new");
  EXPECT_EQ(testing::ReadTextFile(dir / "f.txt"), "old content that is longer");  // unchanged until commit
  out.commit();
  EXPECT_TRUE(out.committed());
  EXPECT_EQ(testing::ReadTextFile(dir / "f.txt"), "new");
  EXPECT_EQ(ListFiles(dir.path()), Files{"f.txt"});
  EXPECT_THROW(out.commit(), std::logic_error);
}

TEST(AtomicOutput, TwoWritersOfOnePathGetDifferentTemps) {
  TempDir dir;
  AtomicOutput a(dir / "same.bin"), b(dir / "same.bin");
  EXPECT_NE(a.temp_path(), b.temp_path());
}

TEST(AtomicOutput, MoveTransfersOwnershipOfTheTemp) {
  TempDir dir;
  std::filesystem::path temp;
  {
    AtomicOutput moved_to = [&] {
      AtomicOutput original(dir / "m.bin");
      temp = original.temp_path();
      return AtomicOutput(std::move(original));
    }();
    EXPECT_TRUE(std::filesystem::exists(temp));  // the moved-from object did not delete it
    EXPECT_EQ(moved_to.temp_path(), temp);
  }
  EXPECT_FALSE(std::filesystem::exists(temp));
}

// Creating the output for `target` must fail with an error that starts with its path and gives
// the reason (the strerror text `reason`).
void ExpectCreateFails(const std::filesystem::path& target, const std::string& reason) {
  try {
    AtomicOutput out(target);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(target.string(), 0), 0u) << msg;
    EXPECT_NE(msg.find(reason), std::string::npos) << msg;
  }
}

TEST(AtomicOutput, ParentThatIsAFileIsAClearError) {
  TempDir dir;
  testing::WriteTextFile(dir / "file", "x");
  ExpectCreateFails(dir / "file/out.bin", "Not a directory");
  EXPECT_EQ(ListFiles(dir.path()), Files{"file"});
}

TEST(AtomicOutput, FailedRenameKeepsTheDestinationAndRemovesTheTemp) {
  TempDir dir;
  std::filesystem::create_directories(dir / "busy/inner");  // a non-empty directory cannot be replaced
  {
    AtomicOutput out(dir / "busy");
    testing::WriteTextFile(out.temp_path(), "data");
    try {
      out.commit();
      FAIL() << "expected an error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot rename"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(out.committed());
  }
  EXPECT_TRUE(std::filesystem::is_directory(dir / "busy/inner"));
  EXPECT_EQ(ListFiles(dir.path()), Files{});
}

// Failures that root cannot bypass (CI runs as root, which ignores permissions): a name over
// NAME_MAX, and a write past RLIMIT_FSIZE (a full disk, as far as the writer can tell).
TEST(AtomicOutput, OverlongNameIsAClearError) {
  TempDir dir;
  ExpectCreateFails(dir / testing::OverlongFileName(dir.path(), ".bin"), "File name too long");
  EXPECT_EQ(ListFiles(dir.path()), Files{});
}

TEST(WriteFileAtomic, WriteFailureKeepsTheDestinationAndRemovesTheTemp) {
  TempDir dir;
  const std::filesystem::path target = dir / "out.bin";
  WriteFileAtomic(target, Bytes("old contents"));
  const std::vector<std::byte> big = testing::RandomBytes(64 * 1024, 5);
  const std::optional<std::string> msg = testing::ErrorUnderFileSizeLimit(4096, [&] { WriteFileAtomic(target, big); });
  ASSERT_TRUE(msg.has_value()) << "a 64 KiB write under a 4 KiB RLIMIT_FSIZE succeeded";
  EXPECT_EQ(msg->rfind(target.string() + ": cannot write: ", 0), 0u) << *msg;
  EXPECT_NE(msg->find("File too large"), std::string::npos) << *msg;  // EFBIG
  EXPECT_EQ(testing::ReadTextFile(target), "old contents");
  EXPECT_EQ(ListFiles(dir.path()), Files{"out.bin"});
  // The same write without the limit goes through: the limit, not the data, made it fail.
  EXPECT_FALSE(testing::ErrorUnderFileSizeLimit(1 << 20, [&] { WriteFileAtomic(target, big); }).has_value());
  EXPECT_EQ(testing::ReadTextFile(target).size(), big.size());
}

}  // namespace
}  // namespace vircam
