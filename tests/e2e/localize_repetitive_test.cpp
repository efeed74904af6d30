// Localization in a repetitive hall (issue 17, "Repetitive scenes"): `vircam synth --scene
// hall-periodic` has floor and ceiling textures repeated unchanged every 5 m and rows of identical
// pillars; the references walk the centre line, the 360° queries a line 5 m to the side, across a
// pillar row. Plain RANSAC on the pooled matches puts the day queries a whole period off (the
// floor's matches agree on the shifted place and outvote the walls'); `vircam localize --verify 8`
// (host/localize/pose_verification.h) keeps the candidate pose that the references, warped to
// it, explain best. Both halves are asserted, so the test fails if the scene stops being hard as
// well as if verification stops working. Numbers at larger sizes: docs/localization.md.
#include <cmath>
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

double DayAccuracy(const fs::path& ds, const fs::path& results, const fs::path& pairs, const fs::path& report,
                   std::string* table) {
  auto r = RunCommand(testing::VircamCommand("eval " + ShellQuote(ds.string()) + " --results " + ShellQuote(results.string()) +
                                             " --pairs " + ShellQuote(pairs.string()) + " --out " + ShellQuote(report.string())));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json metrics = nlohmann::json::parse(testing::ReadTextFile(report / "metrics.json"));
  *table = testing::ReadTextFile(report / "table.md");
  for (const nlohmann::json& g : metrics.at("groups"))
    if (g.at("camera") == "360" && g.at("time") == "day") {
      EXPECT_EQ(g.at("queries"), 8);
      return g.at("accuracy")[0];
    }
  ADD_FAILURE() << "no 360 day group\n" << metrics.dump(1);
  return NAN;
}

TEST(LocalizeRepetitive, VerifiedPosesAreRightWherePlainRansacIsAPeriodOff) {
  testing::TempDir dir;
  const fs::path ds = dir / "hall", plain = dir / "plain", verified = dir / "verified";
  // 12 references at 384 x 192 (at 256 x 128 too few wall features survive for any pose: the
  // true pose has 1-10 inliers), 8 day and 8 night 360° queries, no crops; seed 1 (the method was
  // developed on seed 0).
  auto r = RunCommand(testing::VircamCommand("synth --scene hall-periodic --seed 1 --frames 12 --width 384 --queries 8 "
                                             "--cameras '' --out " + ShellQuote(ds.string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(testing::VircamCommand("localize " + ShellQuote(ds.string()) + " --cameras 360 --out " + ShellQuote(plain.string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path pairs = plain / "pairs-retrieval-plain.txt";
  r = RunCommand(testing::VircamCommand("localize " + ShellQuote(ds.string()) + " --cameras 360 --verify 8 --pairs " +
                                        ShellQuote(pairs.string()) + " --out " + ShellQuote(verified.string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string plain_table, verified_table;
  const double before = DayAccuracy(ds, plain, pairs, dir / "report-plain", &plain_table);
  const double after = DayAccuracy(ds, verified, pairs, dir / "report-verified", &verified_table);
  std::printf("hall-periodic, 360 by day within (0.25 m, 2 deg): plain RANSAC %.1f %%, --verify 8 %.1f %%\n", 100 * before,
              100 * after);
  // Measured (seed 1): 0 % before, 100 % after (8 of 8); asserted: at most 1 of 8 before, at least 7 after.
  EXPECT_LE(before, 0.125) << plain_table;
  EXPECT_GE(after, 0.875) << verified_table;
}

}  // namespace
}  // namespace vircam
