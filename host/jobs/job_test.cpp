#include "host/jobs/job.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

TEST(JobOutputPath, NamesInsideTheFolderAndRefusesTheRest) {
  TempDir d;
  EXPECT_EQ(JobOutputPath(d.path(), "seq/00012.jpg", ".exr"), d / "seq/00012.exr");
  EXPECT_EQ(JobOutputPath(d.path(), "a/./b/../c.png", "_mask.png"), d / "a/c_mask.png");
  for (const char* bad : {"", "/etc/passwd", "../x.jpg", "a/../../x.jpg", "..", ".", "a/.."})
    EXPECT_THROW(JobOutputPath(d.path(), bad, ".exr"), std::runtime_error) << bad;
}

TEST(JobOutputPath, RefusesASymlinkThatLeadsOut) {
  TempDir d, other;
  fs::create_directories(d / "out/inside");
  fs::create_directory_symlink(other.path(), d / "out/escape");
  fs::create_directory_symlink(d / "out/inside", d / "out/alias");
  EXPECT_THROW(JobOutputPath(d / "out", "escape/a.jpg", ".exr"), std::runtime_error);
  EXPECT_EQ(JobOutputPath(d / "out", "alias/a.jpg", ".exr"), d / "out/alias/a.exr");  // stays inside
  EXPECT_NO_THROW(CheckInsideFolder(d / "out", d / "out/new/deeper/x.png"));
  EXPECT_THROW(CheckInsideFolder(d / "out", d / "elsewhere/x.png"), std::runtime_error);
}

TEST(Job, PlansTheShardSkipsWhatExistsAndRemovesStaleTemps) {
  TempDir d;
  std::vector<JobItem> items;
  for (int i = 0; i < 6; ++i) items.push_back({"p" + std::to_string(i), {d / ("p" + std::to_string(i) + ".exr")}});
  testing::WriteTextFile(d / "p2.exr", "done");
  // A temp of p4's writer that was killed (a pid that no longer runs), and one of a live writer.
  pid_t dead = fork();
  if (dead == 0) _exit(0);
  ASSERT_GT(dead, 0);
  waitpid(dead, nullptr, 0);
  const fs::path stale = d / (".p4.exr.tmp." + std::to_string(dead) + ".0123456789abcdef.exr");
  const fs::path live = d / (".p4.exr.tmp." + std::to_string(getpid()) + ".0123456789abcdef.exr");
  testing::WriteTextFile(stale, "half");
  testing::WriteTextFile(live, "half");

  Job job("depth", {.shard = {0, 2}, .summary = {}}, "poses");
  EXPECT_EQ(job.Plan(items), (std::vector<size_t>{0, 4}));  // 2 exists: skipped
  EXPECT_EQ(job.summary().items, 3u);
  EXPECT_EQ(job.summary().skipped, 1u);
  EXPECT_EQ(job.summary().stale_temps_removed, 1u);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));

  Job forced("depth", {.force = true, .shard = {0, 2}, .summary = {}}, "poses");
  EXPECT_EQ(forced.Plan(items), (std::vector<size_t>{0, 2, 4}));
  Job other("depth", {.shard = {1, 2}, .summary = {}}, "poses");
  EXPECT_EQ(other.Plan(items), (std::vector<size_t>{1, 3, 5}));
}

TEST(Job, CountsFailuresAndExitsOneAndWritesTheSummarySchema) {
  TempDir d;
  Job job("render", {.shard = {}, .summary = d / "s.json"}, "poses");
  job.summary().input = "poses.txt";
  job.summary().details = R"({"extra": 3})";
  job.Plan({{"a", {d / "a.png"}}, {"b", {d / "b.png"}}});
  job.Written();
  job.Fail({d / "b.png", "disk full", 1});
  EXPECT_EQ(job.Finish(), 1);
  const auto j = nlohmann::json::parse(testing::ReadTextFile(d / "s.json"));
  EXPECT_EQ(j["schema"], "vircam.job.v1");
  EXPECT_EQ(j["command"], "render");
  EXPECT_EQ(j["ok"], false);
  EXPECT_EQ(j["unit"], "poses");
  EXPECT_EQ(j["items"], 2);
  EXPECT_EQ(j["written"], 1);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_EQ(j["failures"][0]["file"], (d / "b.png").string());
  EXPECT_EQ(j["failures"][0]["reason"], "disk full");
  EXPECT_EQ(j["details"]["extra"], 3);

  Job fine("render", {}, "poses");
  fine.Plan({{"a", {d / "a.png"}}});
  fine.Written();
  EXPECT_EQ(fine.Finish(), 0);
}

TEST(ForEachBatch, CoversEveryIndexOnceInOrder) {
  std::vector<std::pair<size_t, size_t>> calls;
  ForEachBatch(7, 3, [&](size_t b, size_t e) { calls.emplace_back(b, e); });
  EXPECT_EQ(calls, (std::vector<std::pair<size_t, size_t>>{{0, 3}, {3, 6}, {6, 7}}));
  calls.clear();
  ForEachBatch(0, 3, [&](size_t b, size_t e) { calls.emplace_back(b, e); });
  EXPECT_TRUE(calls.empty());
}

}  // namespace
}  // namespace vircam
