#include "engine/core/number_list.h"

#include <gtest/gtest.h>

namespace vircam {
namespace {

TEST(ParseNumberList, SplitsAndConvertsExactly) {
  EXPECT_EQ(ParseNumberList("30,10,0", "--rotate"), (std::vector<double>{30, 10, 0}));
  EXPECT_EQ(ParseNumberList("-1e-3,.5", "--x"), (std::vector<double>{-1e-3, 0.5}));
  EXPECT_EQ(ParseNumberList("7", "--x"), (std::vector<double>{7}));
  EXPECT_EQ(ParseNumberList("1, 2", "--x"), (std::vector<double>{1, 2}));  // strtod skips leading spaces
  EXPECT_TRUE(ParseNumberList("", "--x").empty());
}

TEST(ParseNumberList, AnItemThatIsNotWhollyANumberIsNamed) {
  for (const char* bad : {"1,x,3", "1,2x", "1,,3", "1,2 "}) {
    try {
      ParseNumberList(bad, "--sun");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(std::string("--sun '") + bad + "': '", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find("is not a number"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace vircam
