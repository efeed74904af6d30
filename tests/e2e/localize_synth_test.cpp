// The whole localization chain end to end on a dataset vircam synthesises, with exact ground truth:
// `vircam synth` (the atrium: symmetric, repetitive) -> `vircam localize` with its built-in
// retrieval -> `vircam eval`. Issue 7's goal for 360° queries by day: at least 95% within
// (0.25 m, 2°). The per-camera numbers at the demo's size are in docs/localization.md.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuote;

const nlohmann::json* Group(const nlohmann::json& metrics, const std::string& camera, const std::string& time) {
  for (const nlohmann::json& g : metrics.at("groups"))
    if (g.at("camera") == camera && g.at("time") == time) return &g;
  return nullptr;
}

TEST(LocalizeSynth, Atrium360QueriesByDayAreWithinAQuarterMetreAndTwoDegrees) {
  testing::TempDir dir;
  const fs::path ds = dir / "atrium", res = dir / "results", rep = dir / "report";
  // 12 references at 512 x 256 along the courtyard's loop; 20 day and 20 night 360° queries on
  // another loop 0.7 m to the side; no virtual-camera crops (this test is about the 360° goal).
  auto r = RunCommand(testing::VircamCommand("synth --scene atrium --seed 0 --frames 12 --width 512 --queries 20 "
                                             "--cameras '' --out " + ShellQuote(ds.string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(testing::VircamCommand("localize " + ShellQuote(ds.string()) + " --out " + ShellQuote(res.string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(res / "query_360" / "daytime_360_1.txt"));
  ASSERT_TRUE(fs::exists(res / "pairs-retrieval-plain.txt"));
  r = RunCommand(testing::VircamCommand("eval " + ShellQuote(ds.string()) + " --results " + ShellQuote(res.string()) +
                                        " --pairs " + ShellQuote((res / "pairs-retrieval-plain.txt").string()) +
                                        " --out " + ShellQuote(rep.string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const nlohmann::json metrics = nlohmann::json::parse(testing::ReadTextFile(rep / "metrics.json"));
  const nlohmann::json* day = Group(metrics, "360", "day");
  const nlohmann::json* night = Group(metrics, "360", "night");
  ASSERT_TRUE(day && night) << metrics.dump(1);
  EXPECT_EQ(day->at("queries"), 20);
  EXPECT_EQ(night->at("queries"), 20);
  const double day_fine = day->at("accuracy")[0];
  EXPECT_GE(day_fine, 0.95) << "360° by day within (0.25 m, 2°)\n" << testing::ReadTextFile(rep / "table.md");
  // Night is not a goal (the paper's night numbers are far lower too). Measured (seed 0): no night
  // query within even (5 m, 10°) — 13 of 20 get a pose, all wrong (median 23 m, 155°: too few
  // day/night matches at 512 x 256) — so pose accuracy has no floor to assert; retrieval does:
  // Recall@5 0.80 (16 of 20), asserted >= 0.70 (two queries of margin).
  const nlohmann::json& night_retrieval = night->at("retrieval");
  ASSERT_EQ(night_retrieval.at("k")[1], 5) << night_retrieval.dump();
  EXPECT_GE(double(night_retrieval.at("recall")[1]), 0.70) << "360° by night, Recall@5\n" << night_retrieval.dump();
  std::printf("360 day: %.1f / %.1f / %.1f %%, night: %.1f / %.1f / %.1f %%\n", 100 * day_fine,
              100 * double(day->at("accuracy")[1]), 100 * double(day->at("accuracy")[2]),
              100 * double(night->at("accuracy")[0]), 100 * double(night->at("accuracy")[1]),
              100 * double(night->at("accuracy")[2]));
  // The paper-style table has the 360 row with the same numbers.
  const std::string table = testing::ReadTextFile(rep / "table.md");
  EXPECT_NE(table.find("| 360 |"), std::string::npos) << table;
}

}  // namespace
}  // namespace vircam
