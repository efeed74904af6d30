// `vircam retrieve` (and `vircam localize` without --pairs) on a tiny corridor this test ray-casts
// itself (tests/support/textured_corridor.h): four 360° references 6 m apart, and 360° and
// pinhole queries taken at the references' positions (turned, and 0.2 m off). The true nearest
// reference of every query is known, so each mode must rank it first.
#include <algorithm>
#include <cstdio>
#include <set>

#include <gtest/gtest.h>

#include "engine/core/camera_file.h"
#include "host/dataset/pairs.h"
#include "host/dataset/pose.h"
#include "tests/support/test_support.h"
#include "tests/support/textured_corridor.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuote;

constexpr double kRefZ[] = {-9, -3, 3, 9};

// "q2.png" (built by appending: GCC 12 warns, wrongly, on "q" + std::to_string(i) + ".png").
std::string FileName(char prefix, int i, const char* ext) {
  std::string s(1, prefix);
  s += std::to_string(i);
  s += ext;
  return s;
}

class RetrieveCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    const fs::path s = scene();
    const testing::TexturedCorridor corridor;
    const Camera pano = Camera::Equirect(512, 256);
    const Camera pin(320, 240, PinholeModel{170, 170, 160, 120});
    fs::create_directories(s / "camera_config");
    WriteCameraFile(s / "camera_config/pinhole.yaml", pin);
    PoseList refs, q360, qpin;
    for (int i = 0; i < 4; ++i) {
      const std::string n = FileName('r', i, ".png");
      const Pose p = testing::PoseAt(0, {0, 0, kRefZ[i]});
      Image range;
      WriteImage(s / "mapping/daytime_360_0/image" / n, corridor.Render(pano, p, &range));
      WriteImage(s / "mapping/daytime_360_0/depth" / FileName('r', i, ".exr"), range);
      refs.push_back({n, p});
      const Pose q = testing::PoseAt(40 + 35 * i, {0.2, 0.1, kRefZ[i] + 0.2});
      WriteImage(s / "query_360/daytime_360_1/image" / FileName('q', i, ".png"), corridor.Render(pano, q));
      q360.push_back({FileName('q', i, ".png"), q});
      const Pose qp = testing::PoseAt(i % 2 ? -70 : 70, {-0.2, 0, kRefZ[i] - 0.2});
      WriteImage(s / "query_pinhole/daytime_pinhole_1/image" / FileName('p', i, ".png"), corridor.Render(pin, qp));
      qpin.push_back({FileName('p', i, ".png"), qp});
    }
    WritePoses(s / "mapping/daytime_360_0/camera_pose.json", refs, PoseFormat::Loc360Json);
    WritePoses(s / "query_360/daytime_360_1/camera_pose.json", q360, PoseFormat::Loc360Json);
    WritePoses(s / "query_pinhole/daytime_pinhole_1/camera_pose.json", qpin, PoseFormat::Loc360Json);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path scene() { return *dir_ / "corridor"; }

  // Runs vircam retrieve and checks every query's first reference is the one it was taken at.
  static void Retrieve(const std::string& mode, const fs::path& out, int top_k, const std::string& cameras = "360,pinhole") {
    const auto r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(scene()) + " --out " + ShellQuote(out) + " --mode " + mode +
                                                     " --top-k " + std::to_string(top_k) + " --width 512 --max-features 1000 --clusters 32" +
                                                     " --sphere-width 512 --cameras " + cameras));
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    const RetrievalPairs pairs = ReadPairs(out);
    EXPECT_EQ(pairs.queries.size(), cameras.size() > 3 ? 8u : 4u);
    for (const std::string& q : pairs.queries) {
      SCOPED_TRACE(mode + ": " + q);
      const auto& refs = pairs.references.at(q);
      ASSERT_EQ(refs.size(), size_t(top_k));
      const char digit = q[q.size() - 5];  // ".../q2.png" -> '2'
      EXPECT_EQ(refs[0], std::string("mapping/daytime_360_0/image/r") + digit + ".png") << PairsToText(pairs);
      EXPECT_EQ(std::set<std::string>(refs.begin(), refs.end()).size(), refs.size());  // distinct references
    }
  }
  static testing::TempDir* dir_;
};
testing::TempDir* RetrieveCli::dir_ = nullptr;

// Plain mode for the 360° queries only: a pinhole's 86° against whole panoramas is what VC1 and
// VC2 are for (plain ranks the true reference of one pinhole query here third).
TEST_F(RetrieveCli, PlainRanksTheReferenceAtTheQuerysPlaceFirstAndIsDeterministic) {
  Retrieve("plain", *dir_ / "plain.txt", 2, "360");
  Retrieve("plain", *dir_ / "plain_again.txt", 2, "360");
  EXPECT_EQ(testing::ReadTextFile(*dir_ / "plain.txt"), testing::ReadTextFile(*dir_ / "plain_again.txt"));
}

TEST_F(RetrieveCli, Vc1RanksTheReferenceAtTheQuerysPlaceFirst) { Retrieve("vc1", *dir_ / "vc1.txt", 2); }

TEST_F(RetrieveCli, Vc2RanksDistinctReferencesWithTheQuerysPlaceFirst) { Retrieve("vc2", *dir_ / "vc2.txt", 4); }

TEST_F(RetrieveCli, LocalizeWithoutPairsRetrievesItself) {
  const fs::path res = *dir_ / "res";
  const auto r = RunCommand(testing::VircamCommand("localize " + ShellQuote(scene()) + " --out " + ShellQuote(res) +
                                                   " --cameras 360 --top-k 1 --max-features 1500 --retrieval-width 512"
                                                   " --retrieval-max-features 1500 --retrieval-clusters 32"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("4 queries, 4 localized, 0 failed"), std::string::npos) << r.out;
  const RetrievalPairs pairs = ReadPairs(res / "pairs-retrieval-plain.txt");
  EXPECT_EQ(pairs.queries.size(), 4u);  // the 360 queries only
  const PoseList est = ReadPoses(res / "query_360/daytime_360_1.txt", PoseFormat::Hloc);
  const PoseList gt = ReadPoses(scene() / "query_360/daytime_360_1/camera_pose.json", PoseFormat::Loc360Json);
  ASSERT_EQ(est.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(est[i].name, gt[i].name);
    EXPECT_LT((est[i].pose.center_in_world() - gt[i].pose.center_in_world()).norm(), 0.05) << est[i].name;
  }
  const auto bad = RunCommand(testing::VircamCommand("localize " + ShellQuote(scene()) + " --out " + ShellQuote(res) + " --retrieval-mode vc3"));
  EXPECT_EQ(bad.exit_code, 2);
}

// Bad input: a corrupt reference image fails the run naming the file and writes no pairs file; a
// folder without references is a usage error; an unknown camera too.
TEST(RetrieveCliErrors, ACorruptImageOrNoReferencesAreClearErrors) {
  testing::TempDir dir;
  const fs::path s = dir / "scene";
  Image grey(64, 32, 3, PixelType::U8);
  for (size_t i = 0; i < grey.data.size(); ++i) grey.data[i] = std::byte(uint8_t(i * 37 % 251));
  WriteImage(s / "mapping/daytime_360_0/image/r0.png", grey);
  WriteImage(s / "query_360/daytime_360_1/image/q0.png", grey);
  testing::WriteTextFile(s / "mapping/daytime_360_0/image/r1.png", "not a png");
  const PoseList refs = {{"r0.png", testing::PoseAt(0, {0, 0, 0})}, {"r1.png", testing::PoseAt(0, {0, 0, 1})}};
  WritePoses(s / "mapping/daytime_360_0/camera_pose.json", refs, PoseFormat::Loc360Json);
  WritePoses(s / "query_360/daytime_360_1/camera_pose.json", {{"q0.png", testing::PoseAt(0, {0, 0, 0})}},
             PoseFormat::Loc360Json);
  const fs::path out = dir / "pairs.txt";
  auto r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(s) + " --out " + ShellQuote(out) + " --width 64"));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("r1.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(s) + " --out " + ShellQuote(out) + " --cameras kinect"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("kinect"), std::string::npos) << r.err;
  fs::remove_all(s / "mapping");
  r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(s) + " --out " + ShellQuote(out)));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace vircam
