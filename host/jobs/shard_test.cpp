#include "host/jobs/shard.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace vircam {
namespace {

TEST(Shard, ParsesAndPartitions) {
  const Shard s = Shard::Parse("2/5");
  EXPECT_EQ(s.index, 2u);
  EXPECT_EQ(s.count, 5u);
  EXPECT_EQ(s.ToString(), "2/5");
  // Every item is in exactly one of the N shards.
  for (size_t item = 0; item < 40; ++item) {
    int owners = 0;
    for (size_t i = 0; i < 5; ++i) owners += Shard{i, 5}.Contains(item);
    EXPECT_EQ(owners, 1) << item;
  }
  EXPECT_TRUE(Shard{}.Contains(123));
}

TEST(Shard, RejectsWhatIsNotIOfN) {
  for (const char* bad : {"", "3", "5/5", "6/5", "0/0", "-1/4", "a/4", "1/b", "1/4/2", "1 /4"}) {
    EXPECT_THROW(Shard::Parse(bad), std::invalid_argument) << bad;
  }
  try {
    Shard::Parse("5/5");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0 .. N-1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vircam
