#include "host/dataset/pairs.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::ListFiles;
using testing::TempDir;

TEST(Pairs, ParsesRankedReferencesPerQueryInFileOrder) {
  const RetrievalPairs p = PairsFromText(
      "# retrieval\n"
      "q/b.jpg\tm/3.jpg\r\n"
      "\n"
      "q/a.jpg m/1.jpg\n"
      "q/b.jpg   m/1.jpg\n"
      "q/a.jpg m/2.jpg",
      "pairs.txt");
  EXPECT_EQ(p.queries, (std::vector<std::string>{"q/b.jpg", "q/a.jpg"}));
  EXPECT_EQ(p.references.at("q/b.jpg"), (std::vector<std::string>{"m/3.jpg", "m/1.jpg"}));
  EXPECT_EQ(p.references.at("q/a.jpg"), (std::vector<std::string>{"m/1.jpg", "m/2.jpg"}));
}

TEST(Pairs, ErrorsNameTheFileAndLine) {
  try {
    PairsFromText("a b\nc d e\n", "p.txt");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "p.txt:2: expected 2 fields (query reference), got 3");
  }
  try {
    PairsFromText("a b\n\na b\n", "p.txt");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "p.txt:3: duplicate pair a b");
  }
  EXPECT_THROW(ReadPairs("/nonexistent/pairs.txt"), std::runtime_error);
  // A CR inside a line (found by tests/fuzz/pairs_fuzz.cpp) would become part of a name; CRLF is fine.
  EXPECT_THROW(PairsFromText("a\rb c\n", "p.txt"), std::runtime_error);
  EXPECT_EQ(PairsFromText("a b\r\n", "p.txt").references.at("a"), std::vector<std::string>{"b"});
}

TEST(Pairs, FileRoundTripKeepsOrderAndWritesNothingElse) {
  TempDir dir;
  RetrievalPairs p;
  p.queries = {"query_360/daytime_360_1/image/z.jpg", "query_360/daytime_360_1/image/a.jpg"};
  p.references[p.queries[0]] = {"mapping/daytime_360_0/image/9.jpg", "mapping/daytime_360_0/image/1.jpg"};
  p.references[p.queries[1]] = {"mapping/daytime_360_0/image/5.jpg"};
  WritePairs(dir / "pairs.txt", p);
  EXPECT_EQ(ListFiles(dir.path()), std::vector<std::filesystem::path>{"pairs.txt"});
  const RetrievalPairs back = ReadPairs(dir / "pairs.txt");
  EXPECT_EQ(back.queries, p.queries);
  EXPECT_EQ(back.references, p.references);
  EXPECT_EQ(testing::ReadTextFile(dir / "pairs.txt"), PairsToText(back));

  RetrievalPairs bad;
  bad.queries = {"a b"};
  bad.references["a b"] = {"c"};
  EXPECT_THROW(WritePairs(dir / "bad.txt", bad), std::invalid_argument);
  EXPECT_EQ(ListFiles(dir.path()), std::vector<std::filesystem::path>{"pairs.txt"});
}

// Found by tests/fuzz/pairs_fuzz.cpp: a reference starting with '#' reads (only a line's first field
// starts a comment), so it must also write and read back; a query starting with '#' cannot.
TEST(Pairs, WritesWhatItReads) {
  const RetrievalPairs p = PairsFromText("q #r\n", "p.txt");
  EXPECT_EQ(p.references.at("q"), std::vector<std::string>{"#r"});
  EXPECT_EQ(PairsFromText(PairsToText(p), "back.txt").references, p.references);
  RetrievalPairs bad;
  bad.queries = {"#q"};
  bad.references["#q"] = {"r"};
  EXPECT_THROW(PairsToText(bad), std::invalid_argument);
}

TEST(Pairs, AppendKeepsTheFirstFilesRankingFirst) {
  RetrievalPairs a = PairsFromText("q1 r1\n", "a");
  a.Append(PairsFromText("q2 r2\nq1 r3\n", "b"));
  EXPECT_EQ(a.queries, (std::vector<std::string>{"q1", "q2"}));
  EXPECT_EQ(a.references.at("q1"), (std::vector<std::string>{"r1", "r3"}));
}

TEST(Pairs, ImageKeyDropsTheImageFolderOnly) {
  EXPECT_EQ(PairsImageKey("query_360/daytime_360_1/image/a.jpg"), "query_360/daytime_360_1/a.jpg");
  EXPECT_EQ(PairsImageKey("./query_360\\daytime_360_1\\image\\a.jpg"), "query_360/daytime_360_1/a.jpg");
  EXPECT_EQ(PairsImageKey("query_360/daytime_360_1/a.jpg"), "query_360/daytime_360_1/a.jpg");
  EXPECT_EQ(PairsImageKey("x/myimage/a.jpg"), "x/myimage/a.jpg");  // not a folder named image
  EXPECT_EQ(PairsImageKey("image/a.jpg"), "a.jpg");
}

}  // namespace
}  // namespace vircam
