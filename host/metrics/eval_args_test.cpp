#include "host/metrics/eval_args.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace vircam {
namespace {

TEST(EvalArgs, ThresholdsAndKs) {
  const std::vector<AccuracyThreshold> t = ParseThresholds({"0.25:2", "5:10"});
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].translation_m, 0.25);
  EXPECT_EQ(t[1].rotation_deg, 10);
  EXPECT_THROW(ParseThresholds({"0.25"}), std::invalid_argument);
  EXPECT_THROW(ParseThresholds({"1:x"}), std::invalid_argument);
  EXPECT_EQ(ParseKs({"1", "5", "10"}), (std::vector<int>{1, 5, 10}));
  EXPECT_THROW(ParseKs({"1.5"}), std::invalid_argument);
  // Found by tests/fuzz/cli_spec_fuzz.cpp: 1e10 was converted to int (undefined) before the check.
  EXPECT_THROW(ParseKs({"1e10"}), std::invalid_argument);
  EXPECT_THROW(ParseKs({"-1e300"}), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
