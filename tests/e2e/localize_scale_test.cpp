// `vircam localize` at scale (docs/localization.md, "At scale"), on one tiny synthetic hall: any
// thread count writes the same bytes; shards of queries and `--merge` give one run's results file;
// queries that an earlier run or another shard has in its journal are not localized again; a
// reference cache bounded by `--memory` evicts and still gives the same outputs. (Killed and
// resumed runs: tests/e2e/jobs_cli_test.cpp.)
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuote;

// The scene (8 references at 256 x 128, 4 + 4 360° queries, 8 pinhole crops: 16 queries in 4
// sequences; 4 of the 360° ones get a pose) and a one-thread run of it, made once.
class ScaleScene {
 public:
  static ScaleScene& Get() {
    static ScaleScene s;
    return s;
  }
  fs::path ds() const { return dir_ / "ds"; }
  fs::path plain() const { return dir_ / "plain"; }
  fs::path plain_summary() const { return dir_ / "plain.json"; }
  std::string error;

  // `vircam localize` of the scene into `out` with `extra` options.
  static testing::RunResult Localize(const fs::path& out, const std::string& extra) { return LocalizeScene(Get().ds(), out, extra); }

 private:
  ScaleScene() {
    auto r = RunCommand(testing::VircamCommand("synth --scene hall --frames 8 --width 256 --cameras pinhole --out " +
                                               ShellQuote((dir_ / "ds").string())));
    if (r.exit_code != 0) {
      error = r.out + r.err;
      return;
    }
    r = LocalizeScene(ds(), plain(), "--threads 1 --summary " + ShellQuote(plain_summary().string()));
    if (r.exit_code != 0) error = r.out + r.err;
  }
  static testing::RunResult LocalizeScene(const fs::path& ds, const fs::path& out, const std::string& extra) {
    return RunCommand(testing::VircamCommand("localize " + ShellQuote(ds.string()) + " --reference-width 256 --retrieval-clusters 4 --out " +
                                             ShellQuote(out.string()) + " --hloc-results " + ShellQuote((out / "results.txt").string()) +
                                             " " + extra));
  }
  testing::TempDir dir_;
};

nlohmann::json Summary(const fs::path& file) { return nlohmann::json::parse(testing::ReadTextFile(file)); }

class LocalizeScale : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(ScaleScene::Get().error, ""); }
  testing::TempDir dir_;
};

TEST_F(LocalizeScale, OneAndTwoThreadsWriteTheSameBytes) {
  const auto one = testing::FilesWithoutTimes(ScaleScene::Get().plain());
  const auto r = ScaleScene::Localize(dir_ / "t2", "--threads 2 --summary " + ShellQuote((dir_ / "t2.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto two = testing::FilesWithoutTimes(dir_ / "t2");
  EXPECT_EQ(testing::ListFiles(dir_ / "t2"), testing::ListFiles(ScaleScene::Get().plain()));
  for (const auto& [file, bytes] : one) EXPECT_TRUE(two.count(file) && two.at(file) == bytes) << file << " differs";
  // The comparison covers poses (not only failures), and the results files are whole bytes.
  const std::string results = testing::ReadTextFile(dir_ / "t2" / "results.txt");
  EXPECT_EQ(results, testing::ReadTextFile(ScaleScene::Get().plain() / "results.txt"));
  EXPECT_GE(std::count(results.begin(), results.end(), '\n'), 3) << results;
  const auto j = Summary(dir_ / "t2.json");
  EXPECT_EQ(j["unit"], "queries");
  EXPECT_EQ(j["items"], 16);
  EXPECT_EQ(j["written"], 16);
  EXPECT_EQ(j["details"]["threads"], 2);
  const auto& cams = j["details"]["cameras"];
  ASSERT_TRUE(cams.contains("360") && cams.contains("pinhole")) << j.dump();
  EXPECT_EQ(cams["360"]["queries"], 8);
  EXPECT_EQ(cams["pinhole"]["queries"], 8);
  EXPECT_EQ(cams["360"]["localized"].get<int>() + cams["pinhole"]["localized"].get<int>(), j["details"]["localized"].get<int>());
  EXPECT_GT(cams["360"]["mean_ms"]["features"].get<double>(), 0.0);
  EXPECT_GT(cams["360"]["mean_ms"]["matching"].get<double>(), 0.0);
  // Each query's total time covers its steps (rounded to 0.1 ms each).
  const auto& ms = cams["360"]["mean_ms"];
  EXPECT_GE(ms["query"].get<double>() + 0.25, ms["features"].get<double>() + ms["references"].get<double>() +
                                                  ms["matching"].get<double>() + ms["pose"].get<double>());
  EXPECT_EQ(Summary(dir_ / "t2.json")["details"]["localized"], Summary(ScaleScene::Get().plain_summary())["details"]["localized"]);
}

TEST_F(LocalizeScale, ThreeShardsThenMergeGiveOneRunsResults) {
  const fs::path out = dir_ / "sharded";
  auto r = ScaleScene::Localize(out, "--shard 0/3 --summary " + ShellQuote((dir_ / "s0.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(Summary(dir_ / "s0.json")["items"], 6);  // queries 0, 3, ..., 15 of the 16
  // Two shards missing: --merge localizes nothing, says so, and exits 1.
  r = ScaleScene::Localize(out, "--merge --summary " + ShellQuote((dir_ / "m0.json").string()));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("are in no shard's journal yet"), std::string::npos) << r.err;
  EXPECT_EQ(Summary(dir_ / "m0.json")["details"]["queries"], 0);
  EXPECT_FALSE(fs::exists(out / "query_360" / "daytime_360_1.txt"));
  for (const char* shard : {"1/3", "2/3"}) {
    r = ScaleScene::Localize(out, std::string("--threads 2 --shard ") + shard);
    ASSERT_EQ(r.exit_code, 0) << shard << r.out << r.err;
  }
  r = ScaleScene::Localize(out, "--merge");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(testing::FilesWithoutTimes(out), testing::FilesWithoutTimes(ScaleScene::Get().plain()));
  EXPECT_EQ(testing::ReadTextFile(out / "results.txt"), testing::ReadTextFile(ScaleScene::Get().plain() / "results.txt"));
}

TEST_F(LocalizeScale, QueriesInAJournalAreNotLocalizedAgain) {
  const fs::path out = dir_ / "resumed";
  auto r = ScaleScene::Localize(out, "--shard 1/2");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // Half of every sequence is in shard 1's journals; a plain run does only the other half.
  size_t journals = 0;
  for (const fs::path& f : testing::ListFiles(out)) journals += f.extension() == ".journal";
  EXPECT_EQ(journals, 4u);
  r = ScaleScene::Localize(out, "--summary " + ShellQuote((dir_ / "r.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = Summary(dir_ / "r.json");
  EXPECT_EQ(j["items"], 16);
  EXPECT_EQ(j["skipped"], 8);
  EXPECT_EQ(j["written"], 8);
  EXPECT_EQ(j["details"]["queries"], 8);
  EXPECT_EQ(testing::FilesWithoutTimes(out), testing::FilesWithoutTimes(ScaleScene::Get().plain()));  // journals gone too
  // The summary's per-camera counts cover the journals' queries too.
  EXPECT_EQ(j["details"]["cameras"]["360"]["queries"], 8);
}

TEST_F(LocalizeScale, ABoundedReferenceCacheEvictsAndGivesTheSameOutputs) {
  // One reference (256 x 128 depth, its features) is a few hundred kB: 600 kB holds about two.
  const auto r = ScaleScene::Localize(dir_ / "small", "--threads 2 --memory 600K --summary " + ShellQuote((dir_ / "c.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto c = Summary(dir_ / "c.json")["details"]["reference_cache"];
  const auto all = Summary(ScaleScene::Get().plain_summary())["details"]["reference_cache"];
  EXPECT_EQ(c["budget_bytes"], 600 * 1024);
  EXPECT_GT(c["evictions"].get<size_t>(), 0u) << c.dump();
  EXPECT_GT(c["misses"].get<size_t>(), all["misses"].get<size_t>()) << "evicted references are loaded again";
  EXPECT_EQ(all["evictions"], 0);
  // Over the budget by at most the one just loaded (the largest of the 8, < the whole set / 2).
  EXPECT_LT(c["peak_bytes"].get<size_t>(), 600 * 1024 + all["peak_bytes"].get<size_t>() / 2) << c.dump();
  EXPECT_EQ(testing::FilesWithoutTimes(dir_ / "small"), testing::FilesWithoutTimes(ScaleScene::Get().plain()));
}

}  // namespace
}  // namespace vircam
