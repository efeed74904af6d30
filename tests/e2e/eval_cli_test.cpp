// `vircam eval SCENE --results DIR --out REPORT` end to end on a tiny scene made here: the report's
// numbers against hand-computed ones, and the exit codes for bad input.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/dataset/pose.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::ListFiles;
using testing::RunCommand;
using testing::ShellQuote;

std::string Vircam(const std::string& args) { return testing::VircamCommand(args); }

Pose At(double x, double yaw_deg) {
  return Pose::FromWorldFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ())),
                                Eigen::Vector3d(x, 0, 0));
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path s = scene();
    fs::create_directories(s / "mapping/daytime_360_0");
    WritePoses(s / "mapping/daytime_360_0/camera_pose.json", {{"m0.jpg", At(0, 0)}, {"m1.jpg", At(30, 0)}},
               PoseFormat::Loc360Json);
    for (const char* seq : {"query_360/daytime_360_1", "query_360/nighttime_360_1", "query_fisheye1/daytime_fisheye1_1"}) {
      fs::create_directories(s / seq);
      WritePoses(s / seq / "camera_pose.json", {{"q0.jpg", At(1, 0)}, {"q1.jpg", At(29, 90)}}, PoseFormat::Loc360Json);
    }
    // 360 day: q0 0.1 m / 1° off, q1 0.4 m / 4° off; 360 night: q0 exact, q1 missing;
    // fisheye1: no results file at all.
    WritePoses(dir_ / "res/query_360/daytime_360_1.txt", {{"q0.jpg", At(1.1, 1)}, {"q1.jpg", At(29.4, 94)}},
               PoseFormat::Hloc);
    WritePoses(dir_ / "res/query_360/nighttime_360_1.txt", {{"q0.jpg", At(1, 0)}}, PoseFormat::Hloc);
    testing::WriteTextFile(dir_ / "pairs.txt",
                           "query_360/daytime_360_1/image/q0.jpg mapping/daytime_360_0/image/m1.jpg\n"
                           "query_360/daytime_360_1/image/q0.jpg mapping/daytime_360_0/image/m0.jpg\n"
                           "query_360/daytime_360_1/image/q1.jpg mapping/daytime_360_0/image/m1.jpg\n");
  }
  fs::path scene() const { return dir_ / "atrium"; }
  testing::TempDir dir_;
};

TEST_F(EvalCli, WritesTheReportWithHandComputedNumbers) {
  const auto r = RunCommand(Vircam("eval " + ShellQuote(scene()) + " --results " + ShellQuote(dir_ / "res") +
                                   " --out " + ShellQuote(dir_ / "report") + " --pairs " + ShellQuote(dir_ / "pairs.txt") +
                                   " --k 1,2"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("query_fisheye1/daytime_fisheye1_1.txt; its queries count as failed"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("| fisheye1 | 0.0 / 0.0 / 0.0 | - | 0.0 / 0.0 / 0.0 | 2 (0) | inf / inf | - | - |"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(ListFiles(dir_ / "report"),
            (std::vector<fs::path>{"accuracy_levels.png", "cumulative_errors.png", "metrics.csv", "metrics.json",
                                   "queries.csv", "table.md"}));
  const auto j = nlohmann::json::parse(testing::ReadTextFile(dir_ / "report/metrics.json"));
  EXPECT_EQ(j["retrieval_distance_m"], 10.0);
  const auto& g = j["groups"];
  ASSERT_EQ(g.size(), 5u);  // 360 day, night, all; fisheye1 day, all
  EXPECT_EQ(g[0]["camera"], "360");
  EXPECT_EQ(g[0]["time"], "day");
  EXPECT_EQ(g[0]["accuracy"], (std::vector<double>{0.5, 1, 1}));  // q1's 0.4 m / 4° is within level 2 only
  EXPECT_NEAR(g[0]["median_translation_m"].get<double>(), 0.25, 1e-9);
  EXPECT_NEAR(g[0]["median_rotation_deg"].get<double>(), 2.5, 1e-9);
  EXPECT_EQ(g[0]["retrieval"]["recall"], (std::vector<double>{0.5, 1}));  // q0: m1 29 m away, m0 1 m
  EXPECT_EQ(g[0]["retrieval"]["precision"], (std::vector<double>{0.5, 0.5}));
  EXPECT_EQ(g[1]["time"], "night");
  EXPECT_EQ(g[1]["accuracy"], (std::vector<double>{0.5, 0.5, 0.5}));
  EXPECT_TRUE(g[1]["median_translation_m"].is_null());  // {0, inf}
  EXPECT_EQ(g[2]["time"], "all");
  EXPECT_EQ(g[2]["queries"], 4);
  EXPECT_EQ(g[2]["localized"], 3);
  EXPECT_EQ(g[3]["camera"], "fisheye1");
  EXPECT_EQ(g[3]["localized"], 0);
}

TEST_F(EvalCli, BadInputExitCodes) {
  const std::string base = "eval " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "report");
  auto r = RunCommand(Vircam(base + " --results " + ShellQuote(dir_ / "res") + " --thresholds 0.25"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("metres:degrees"), std::string::npos) << r.err;
  r = RunCommand(Vircam(base + " --results " + ShellQuote(dir_ / "nope")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nope: no such results folder or file"), std::string::npos) << r.err;
  testing::WriteTextFile(dir_ / "res/query_360/daytime_360_1.txt", "q0.jpg 1 0 0 0 1 2 3\nq0.jpg 1 0 0 0 1 2 3\n");
  r = RunCommand(Vircam(base + " --results " + ShellQuote(dir_ / "res")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("daytime_360_1.txt:2"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "report"));  // nothing written on failure
}

}  // namespace
}  // namespace vircam
