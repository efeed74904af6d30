// hloc's files written by tests/hloc/hloc_files.py with h5py, following hloc's own writers (not
// vircam's), read by vircam: features (nested names, D x N descriptors, float16, hloc's pixel
// convention), matches under every pair key hloc's find_pair accepts, global descriptors through
// `vircam retrieve` in plain, VC1 and VC2 modes, and the files a reader must refuse.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/dataset/pairs.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "host/localize/hloc_import.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::RunCommand;
using testing::ShellQuote;

// Runs tests/hloc/hloc_files.py COMMAND SPEC OUT FLAGS with Debian's python3 (python3-h5py).
void HlocPy(const std::string& args) {
  const auto r = RunCommand("/usr/bin/python3 " + ShellQuote(testing::SourceDir() / "tests/hloc/hloc_files.py") + " " + args);
  ASSERT_EQ(r.exit_code, 0) << args << "\n" << r.out << r.err;
}

void WriteSpec(const fs::path& path, const json& spec) { testing::WriteTextFile(path, spec.dump()); }

TEST(HlocFiles, KeypointsAreHlocsConventionPlusHalfAPixel) {
  testing::TempDir dir;
  // Positions in vircam's convention (pixel centres at +0.5), some at pixel centres, some between;
  // the detector ran on the image downscaled 2x (hloc's resize_max), so hloc rescaled its output.
  const std::vector<std::array<double, 2>> u = {{0.5, 0.5}, {10.5, 3.5}, {17.25, 9.75}, {63.5, 31.5}};
  json spec = {{"images", {{"mapping/daytime_360_0/image/r0.png", {{"keypoints", u}, {"scale", 2.0}, {"image_size", {64, 32}}, {"dim", 4}}},
                           {"q.png", {{"keypoints", u}, {"image_size", {64, 32}}}}}}};
  WriteSpec(dir / "spec.json", spec);
  HlocPy("features " + ShellQuote(dir / "spec.json") + " " + ShellQuote(dir / "f32.h5"));
  HlocPy("features " + ShellQuote(dir / "spec.json") + " " + ShellQuote(dir / "f16.h5") + " --as-half");
  HlocPy("features " + ShellQuote(dir / "spec.json") + " " + ShellQuote(dir / "wrong.h5") + " --half-pixel-mistake");
  for (const char* file : {"f32.h5", "f16.h5"}) {
    SCOPED_TRACE(file);
    const HlocFeatureFile f(dir / file);
    for (const char* name : {"mapping/daytime_360_0/image/r0.png", "q.png"}) {
      const auto feats = f.Read(name);
      ASSERT_TRUE(feats) << name;
      ASSERT_EQ(feats->size(), u.size());
      for (size_t i = 0; i < u.size(); ++i) {
        // float16 has 1/32-pixel steps below 64: the tolerance a half-pixel mistake cannot meet.
        EXPECT_NEAR(feats->keypoints[i].x(), u[i][0], 0.02) << name << " " << i;
        EXPECT_NEAR(feats->keypoints[i].y(), u[i][1], 0.02) << name << " " << i;
      }
      EXPECT_EQ(f.ImageSize(name), (std::array<int, 2>{64, 32}));
    }
    const auto r0 = f.Read("mapping/daytime_360_0/image/r0.png");
    ASSERT_EQ(r0->dim, 4);  // stored 4 x N, read as N rows of 4: each row is unit length
    for (size_t i = 0; i < r0->size(); ++i) {
      double n = 0;
      for (int j = 0; j < 4; ++j) n += double(r0->descriptor(i)[j]) * r0->descriptor(i)[j];
      EXPECT_NEAR(n, 1.0, 2e-3) << i;
    }
    EXPECT_FALSE(f.Read("mapping/daytime_360_0/image/none.png"));
  }
  // The file written with the half-pixel mistake is off by exactly that: this test would catch it.
  const auto wrong = HlocFeatureFile(dir / "wrong.h5").Read("q.png");
  EXPECT_NEAR(wrong->keypoints[1].x() - u[1][0], 0.5, 1e-6);
}

TEST(HlocFiles, MatchesUnderEveryPairKeyAndOrder) {
  testing::TempDir dir;
  const std::string q = "query_360/daytime_360_1/image/q0.png", r = "mapping/daytime_360_0/image/r0.png";
  // q has 4 keypoints, r has 3; q's keypoint i matches r's matches0[i].
  const json spec = {{"pairs", {{{"query", q}, {"reference", r}, {"matches0", {2, -1, 0, 1}}, {"reference_keypoints", 3}}}}};
  WriteSpec(dir / "spec.json", spec);
  const std::vector<Match> expected = {{0, 2}, {2, 0}, {3, 1}};
  for (const std::string flags : {"", "--reverse", "--old", "--old --reverse"}) {
    SCOPED_TRACE(flags);
    HlocPy("matches " + ShellQuote(dir / "spec.json") + " " + ShellQuote(dir / "m.h5") + " " + flags);
    const auto m = HlocMatchFile(dir / "m.h5").Read(q, r, 4, 3);
    ASSERT_TRUE(m);
    ASSERT_EQ(m->size(), expected.size());
    for (size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ((*m)[i].query, expected[i].query) << i;
      EXPECT_EQ((*m)[i].reference, expected[i].reference) << i;
    }
    EXPECT_FALSE(HlocMatchFile(dir / "m.h5").Read(q, "mapping/daytime_360_0/image/r1.png", 4, 3));
  }
}

TEST(HlocFiles, HostileFilesAreErrorsNamingFileDatasetAndExpectation) {
  testing::TempDir dir;
  HlocPy("hostile " + ShellQuote(dir.path()));
  auto error = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(no error)";
  };
  const std::pair<const char*, std::string> features[] = {
      {"keypoints_nx3.h5", "keypoints_nx3.h5: a/img.png/keypoints: shape 4x3, expected N x 2"},
      {"descriptors_int.h5", "descriptors_int.h5: a/img.png/descriptors: integer data, expected float (D x N float descriptors)"},
      {"keypoints_missing.h5", "keypoints_missing.h5: a/img.png/keypoints: missing, expected a dataset"},
      {"keypoints_group.h5", "keypoints_group.h5: a/img.png/keypoints: is a group, expected a dataset"}};
  for (const auto& [file, message] : features) {
    const std::string e = error([&] { HlocFeatureFile(dir / file).Read("a/img.png"); });
    EXPECT_NE(e.find(message), std::string::npos) << e;
  }
  std::string e = error([&] { HlocMatchFile(dir / "matches_long.h5").Read("q/a.png", "m/r.png", 4, 3); });
  EXPECT_NE(e.find("matches_long.h5: q-a.png/m-r.png/matches0: shape 7, expected 4 (one per keypoint of q/a.png)"), std::string::npos) << e;
  e = error([&] { HlocMatchFile(dir / "matches_float.h5").Read("q/a.png", "m/r.png", 4, 3); });
  EXPECT_NE(e.find("matches_float.h5: q-a.png/m-r.png/matches0: float data, expected integers"), std::string::npos) << e;
  e = error([&] { ReadHlocGlobalDescriptors({dir / "global_2d.h5"}); });
  EXPECT_NE(e.find("global_2d.h5: q/a.png/global_descriptor: shape 2x8, expected D"), std::string::npos) << e;
}

// A scene of 3 references and 2 pinhole queries (1x1 images: retrieval from imported descriptors
// reads names, not pixels) and descriptors chosen so that each mode has one right answer.
class HlocRetrieve : public ::testing::Test {
 protected:
  void SetUp() override {
    const Image px(2, 1, 1, PixelType::U8);
    for (int i = 0; i < 3; ++i) {
      WriteImage(scene() / ("mapping/daytime_360_0/image/r" + std::to_string(i) + ".png"), px);
      refs_.push_back("mapping/daytime_360_0/image/r" + std::to_string(i) + ".png");
    }
    PoseList refs;
    // Appended, not `"r" + std::to_string(i) + ".png"`: that trips GCC 12's false -Wrestrict.
    for (int i = 0; i < 3; ++i) refs.push_back({std::string("r").append(std::to_string(i)).append(".png"), Pose()});
    WritePoses(scene() / "mapping/daytime_360_0/camera_pose.json", refs, PoseFormat::Loc360Json);
    for (const char* q : {"p0.png", "p1.png"}) WriteImage(scene() / "query_pinhole/daytime_pinhole_1/image" / q, px);
    WritePoses(scene() / "query_pinhole/daytime_pinhole_1/camera_pose.json", {{"p0.png", Pose()}, {"p1.png", Pose()}}, PoseFormat::Loc360Json);
    testing::WriteTextFile(scene() / "camera_config/pinhole.yaml", "imgw: 2\nimgh: 1\nfx: 1\nfy: 1\ncx: 1\ncy: 0.5\n");
  }
  fs::path scene() const { return dir_ / "scene"; }
  std::vector<std::string> Ranked(const fs::path& pairs, const std::string& query) {
    return ReadPairs(pairs).references.at(query);
  }
  testing::TempDir dir_;
  std::vector<std::string> refs_;
};

json Unit(std::vector<double> x) {
  double n = 0;
  for (double a : x) n += a * a;
  for (double& a : x) a /= std::sqrt(n);
  return x;
}

TEST_F(HlocRetrieve, PlainVc1AndVc2RankByTheImportedDescriptors) {
  const std::string p0 = "query_pinhole/daytime_pinhole_1/image/p0.png", p1 = "query_pinhole/daytime_pinhole_1/image/p1.png";
  // Plain: the queries' own descriptors and the panoramas'.
  json plain = {{"images",
                 {{refs_[0], {{"descriptor", Unit({1, 0, 0})}, {"image_size", {2, 1}}}},
                  {refs_[1], {{"descriptor", Unit({0, 1, 0})}, {"image_size", {2, 1}}}},
                  {refs_[2], {{"descriptor", Unit({0, 0, 1})}, {"image_size", {2, 1}}}},
                  {p0, {{"descriptor", Unit({0.2, 0.9, 0.1})}, {"image_size", {48, 30}}}},
                  {p1, {{"descriptor", Unit({0.1, 0.3, 0.9})}, {"image_size", {48, 30}}}}}}};
  WriteSpec(dir_ / "plain.json", plain);
  HlocPy("global " + ShellQuote(dir_ / "plain.json") + " " + ShellQuote(dir_ / "plain.h5") + " --as-half");
  auto r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "plain.txt") +
                                             " --top-k 2 --global-descriptors " + ShellQuote(dir_ / "plain.h5")));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(Ranked(dir_ / "plain.txt", p0), (std::vector<std::string>{refs_[1], refs_[0]}));
  EXPECT_EQ(Ranked(dir_ / "plain.txt", p1), (std::vector<std::string>{refs_[2], refs_[1]}));

  // VC1: the spheres' descriptors (vircam vc1 wrote them as .jpg); the crops' own would be refused.
  json vc1 = {{"images",
               {{refs_[0], {{"descriptor", Unit({1, 0, 0})}, {"image_size", {2, 1}}}},
                {refs_[1], {{"descriptor", Unit({0, 1, 0})}, {"image_size", {2, 1}}}},
                {refs_[2], {{"descriptor", Unit({0, 0, 1})}, {"image_size", {2, 1}}}},
                {"query_pinhole/daytime_pinhole_1/image/p0.jpg", {{"descriptor", Unit({0.9, 0.1, 0.2})}, {"image_size", {64, 32}}}},
                {"query_pinhole/daytime_pinhole_1/image/p1.jpg", {{"descriptor", Unit({0.9, 0.2, 0.1})}, {"image_size", {64, 32}}}}}}};
  WriteSpec(dir_ / "vc1.json", vc1);
  HlocPy("global " + ShellQuote(dir_ / "vc1.json") + " " + ShellQuote(dir_ / "vc1.h5"));
  r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "vc1.txt") +
                                        " --mode vc1 --top-k 1 --global-descriptors " + ShellQuote(dir_ / "vc1.h5")));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(Ranked(dir_ / "vc1.txt", p0), (std::vector<std::string>{refs_[0]}));
  r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "bad.txt") +
                                        " --mode vc1 --global-descriptors " + ShellQuote(dir_ / "plain.h5")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("p0.png/image_size: 48x30, expected a 2:1 equirect"), std::string::npos) << r.err;

  // VC2: only views (the index as vircam vc2 writes it); r2's second view wins for p0, whose
  // descriptor is far from every panorama's own.
  json index = {{"cube_faces", 6}, {"views", json::array()}};
  json views = {{"images", json::object()}};
  const std::vector<std::vector<std::vector<double>>> v = {{{1, 0, 0}, {0.5, 0.5, 0}}, {{0, 1, 0}, {0, 0.5, 0.5}}, {{0, 0, 1}, {0.1, 0.1, 0.98}}};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 2; ++k) {
      const std::string view = "mapping/daytime_360_0/r" + std::to_string(i) + "/cube_" + (k ? "right" : "front") + ".jpg";
      index["views"].push_back({{"view", view}, {"reference", refs_[size_t(i)]}, {"camera", "cube_face"}});
      views["images"][view] = {{"descriptor", Unit(v[size_t(i)][size_t(k)])}, {"image_size", {8, 8}}};
    }
  views["images"][p0] = {{"descriptor", Unit({0.1, 0.1, 0.98})}};
  views["images"][p1] = {{"descriptor", Unit({0.5, 0.5, 0})}};
  testing::WriteTextFile(dir_ / "vc2/vc2_index.json", index.dump());
  WriteSpec(dir_ / "vc2.json", views);
  HlocPy("global " + ShellQuote(dir_ / "vc2.json") + " " + ShellQuote(dir_ / "vc2.h5"));
  r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "vc2.txt") +
                                        " --mode vc2 --top-k 1 --global-descriptors " + ShellQuote(dir_ / "vc2.h5") + " --vc2-index " +
                                        ShellQuote(dir_ / "vc2/vc2_index.json")));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(Ranked(dir_ / "vc2.txt", p0), (std::vector<std::string>{refs_[2]}));
  EXPECT_EQ(Ranked(dir_ / "vc2.txt", p1), (std::vector<std::string>{refs_[0]}));

  // A query with no descriptor is an error naming it; vc2 without the index is a usage error.
  r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "bad.txt") +
                                        " --global-descriptors " + ShellQuote(dir_ / "vc2.h5")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no global_descriptor for reference mapping/daytime_360_0/image/r0.png"), std::string::npos) << r.err;
  r = RunCommand(testing::VircamCommand("retrieve " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "bad.txt") +
                                        " --mode vc2 --global-descriptors " + ShellQuote(dir_ / "vc2.h5")));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad.txt"));
}

}  // namespace
}  // namespace vircam
