#include "host/metrics/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "host/io/image_io.h"
#include "host/metrics/report.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::Quaterniond AxisAngleDeg(double deg, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()));
}

// The formula as the paper writes it, on matrices: the reference for the quaternion form.
double ArccosRotationErrorDeg(const Pose& gt, const Pose& est) {
  const Eigen::Matrix3d r = gt.rotation.toRotationMatrix().transpose() * est.rotation.toRotationMatrix();
  return std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(PoseError, KnownRotationAndCentreOffset) {
  const Pose gt = Pose::FromWorldFromCam(AxisAngleDeg(40, {1, 2, 3}), {1, 2, 3});
  // The estimate: the gt camera turned 7° about its own (0, 1, 1) axis, centre moved by (0.75, 1, 0)
  // (all exact in binary: |(0.75, 1, 0)| = 1.25 exactly).
  const Eigen::Quaterniond world_from_est = AxisAngleDeg(40, {1, 2, 3}) * AxisAngleDeg(7, {0, 1, 1});
  const Pose est = Pose::FromWorldFromCam(world_from_est, Eigen::Vector3d(1.75, 3, 3));
  const PoseError e = ComputePoseError(gt, est);
  EXPECT_NEAR(e.translation_m, 1.25, 1e-12);
  EXPECT_NEAR(e.rotation_deg, 7.0, 1e-9);
  EXPECT_NEAR(e.rotation_deg, ArccosRotationErrorDeg(gt, est), 1e-6);
  // Symmetric, and zero for the same pose.
  EXPECT_NEAR(ComputePoseError(est, gt).rotation_deg, 7.0, 1e-9);
  EXPECT_EQ(ComputePoseError(gt, gt).translation_m, 0.0);
  EXPECT_NEAR(ComputePoseError(gt, gt).rotation_deg, 0.0, 1e-12);
}

TEST(PoseError, AgreesWithTheArccosFormulaOverManyAngles) {
  for (double deg : {0.5, 2.0, 10.0, 45.0, 90.0, 135.0, 179.0}) {
    const Pose gt = Pose::FromWorldFromCam(AxisAngleDeg(deg * 0.3, {0, 0, 1}), {0, 0, 0});
    Pose est = gt;
    est.rotation = AxisAngleDeg(deg, {1, -1, 0.5}) * gt.rotation;  // the sign of q must not matter
    est.rotation.coeffs() = -est.rotation.coeffs();
    EXPECT_NEAR(ComputePoseError(gt, est).rotation_deg, deg, 1e-9) << deg;
    EXPECT_NEAR(ComputePoseError(gt, est).rotation_deg, ArccosRotationErrorDeg(gt, est), 1e-5) << deg;
  }
}

TEST(Accuracy, AnErrorEqualToAThresholdIsWithin) {
  const auto levels = Loc360Thresholds();
  ASSERT_EQ(levels.size(), 3u);
  EXPECT_EQ(levels[0].translation_m, 0.25);
  EXPECT_EQ(levels[0].rotation_deg, 2.0);
  EXPECT_EQ(levels[1].translation_m, 0.5);
  EXPECT_EQ(levels[1].rotation_deg, 5.0);
  EXPECT_EQ(levels[2].translation_m, 5.0);
  EXPECT_EQ(levels[2].rotation_deg, 10.0);
  EXPECT_TRUE(levels[0].Contains({0.25, 2.0}));
  EXPECT_FALSE(levels[0].Contains({std::nextafter(0.25, 1.0), 0.0}));
  EXPECT_FALSE(levels[0].Contains({0.0, std::nextafter(2.0, 3.0)}));
  EXPECT_TRUE(levels[1].Contains({std::nextafter(0.25, 1.0), 5.0}));
  // Both must hold: a precise position with a wrong orientation is not localized.
  EXPECT_FALSE(levels[2].Contains({0.0, 11.0}));

  // A translation tie through ComputePoseError (0.25 is exact in binary).
  const Pose gt = Pose::FromWorldFromCam(Eigen::Quaterniond::Identity(), {1, 0, 0});
  const Pose est = Pose::FromWorldFromCam(Eigen::Quaterniond::Identity(), {1.25, 0, 0});
  EXPECT_EQ(ComputePoseError(gt, est).translation_m, 0.25);
  EXPECT_TRUE(levels[0].Contains(ComputePoseError(gt, est)));
}

TEST(Median, OddEvenAndInfinite) {
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 2, 3}), 2.5);
  EXPECT_EQ(Median({1, kInf}), kInf);
  EXPECT_EQ(Median({1, 2, kInf}), 2);
  EXPECT_TRUE(std::isnan(Median({})));
}

QueryOutcome Outcome(std::string camera, TimeOfDay t, std::optional<PoseError> e,
                     std::optional<std::vector<bool>> within = std::nullopt) {
  QueryOutcome o;
  o.camera = std::move(camera);
  o.time = t;
  o.error = e;
  o.retrieved_within = std::move(within);
  return o;
}

// Worked by hand. pinhole by day: errors (0.1 m, 1°), (0.3 m, 1°), (1 m, 6°) and one failed;
// by night: one failed. 360 by day: one exact.
TEST(Summarize, HandComputedGroups) {
  std::vector<QueryOutcome> q = {
      Outcome("pinhole", TimeOfDay::Day, PoseError{0.1, 1}, std::vector<bool>{false, true}),
      Outcome("pinhole", TimeOfDay::Day, PoseError{0.3, 1}, std::vector<bool>{false, false, false, false, false, true}),
      Outcome("pinhole", TimeOfDay::Day, PoseError{1.0, 6}, std::vector<bool>{true}),
      Outcome("pinhole", TimeOfDay::Day, std::nullopt),  // not in the pairs: a retrieval miss too
      Outcome("pinhole", TimeOfDay::Night, std::nullopt),
      Outcome("360", TimeOfDay::Day, PoseError{0, 0}),
  };
  const auto g = SummarizeOutcomes(q, {});
  ASSERT_EQ(g.size(), 5u);  // 360 day, 360 all, pinhole day, night, all ("360" first)
  EXPECT_EQ(g[0].camera, "360");
  EXPECT_EQ(g[0].time, "day");
  EXPECT_EQ(g[1].time, "all");
  EXPECT_EQ(g[0].accuracy, (std::vector<double>{1, 1, 1}));
  EXPECT_FALSE(g[0].retrieval);

  const GroupMetrics& day = g[2];
  EXPECT_EQ(day.camera, "pinhole");
  EXPECT_EQ(day.time, "day");
  EXPECT_EQ(day.queries, 4u);
  EXPECT_EQ(day.localized, 3u);
  EXPECT_EQ(day.accuracy, (std::vector<double>{0.25, 0.5, 0.75}));
  EXPECT_DOUBLE_EQ(day.median_translation_m, 0.65);  // (0.3 + 1) / 2 of {0.1, 0.3, 1, inf}
  EXPECT_DOUBLE_EQ(day.median_rotation_deg, 3.5);    // (1 + 6) / 2 of {1, 1, 6, inf}
  ASSERT_TRUE(day.retrieval);
  EXPECT_EQ(day.retrieval->queries, 4u);
  EXPECT_EQ(day.retrieval->ks, (std::vector<int>{1, 5, 10}));
  EXPECT_EQ(day.retrieval->recall, (std::vector<double>{0.25, 0.5, 0.75}));
  EXPECT_DOUBLE_EQ(day.retrieval->precision[0], 0.25);                  // (0 + 0 + 1 + 0) / 4
  EXPECT_DOUBLE_EQ(day.retrieval->precision[1], (0.2 + 0 + 0.2) / 4);  // a short list still divides by k
  EXPECT_DOUBLE_EQ(day.retrieval->precision[2], (0.1 + 0.1 + 0.1) / 4);
  EXPECT_EQ(day.translation_errors_m, (std::vector<double>{0.1, 0.3, 1.0}));

  const GroupMetrics& night = g[3];
  EXPECT_EQ(night.time, "night");
  EXPECT_EQ(night.localized, 0u);
  EXPECT_EQ(night.accuracy, (std::vector<double>{0, 0, 0}));
  EXPECT_EQ(night.median_translation_m, kInf);
  EXPECT_FALSE(night.retrieval);

  const GroupMetrics& all = g[4];
  EXPECT_EQ(all.queries, 5u);
  EXPECT_EQ(all.accuracy, (std::vector<double>{0.2, 0.4, 0.6}));
  EXPECT_EQ(all.median_translation_m, 1.0);  // {0.1, 0.3, 1, inf, inf}
  EXPECT_EQ(all.median_rotation_deg, 6.0);
  EXPECT_EQ(all.retrieval->recall, (std::vector<double>{0.2, 0.4, 0.6}));
}

TEST(Summarize, OptionsAreChecked) {
  EvalOptions o;
  o.ks = {0};
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.thresholds = {{-1, 2}};
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.retrieval_distance_m = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

TEST(RetrievalDistance, FiveMetresForConcourseTenElsewhere) {
  EXPECT_EQ(Loc360RetrievalDistance("/data/360Loc/concourse"), 5.0);
  EXPECT_EQ(Loc360RetrievalDistance("/data/360Loc/Concourse/"), 5.0);
  EXPECT_EQ(Loc360RetrievalDistance("/data/360Loc/atrium"), 10.0);
  EXPECT_EQ(Loc360RetrievalDistance("hall"), 10.0);
}

Pose At(double x, double y, double z, double yaw_deg = 0) {
  return Pose::FromWorldFromCam(AxisAngleDeg(yaw_deg, {0, 0, 1}), {x, y, z});
}

void WriteJson(const fs::path& path, const PoseList& poses) {
  fs::create_directories(path.parent_path());
  WritePoses(path, poses, PoseFormat::Loc360Json);
}

// A concourse scene (d = 5 m): references at x = 0, 4 and 20; two 360 queries by day, one pinhole
// query by night whose results file is missing.
void MakeScene(const fs::path& root) {
  WriteJson(root / "mapping/daytime_360_1/camera_pose.json",
            {{"r0.jpg", At(0, 0, 0)}, {"r1.jpg", At(4, 0, 0)}, {"r2.jpg", At(20, 0, 0)}});
  WriteJson(root / "query_360/daytime_360_2/camera_pose.json", {{"a.jpg", At(1, 0, 0, 30)}, {"b.jpg", At(19, 0, 0)}});
  WriteJson(root / "query_pinhole/nighttime_pinhole_1/camera_pose.json", {{"a_0.jpg", At(1, 0, 0, 30)}});
}

TEST(EvaluateScene, ReadsGroundTruthResultsAndPairs) {
  TempDir dir;
  const fs::path root = dir / "concourse";
  MakeScene(root);
  const fs::path results = dir / "results";
  // a: 0.2 m and 3° off; b: exact; plus a line for an image the sequence does not have.
  Pose a_est = At(1.2, 0, 0, 33);
  WritePoses(results / "query_360/daytime_360_2.txt", {{"a.jpg", a_est}, {"b.jpg", At(19, 0, 0)}, {"zz.jpg", At(0, 0, 0)}},
             PoseFormat::Hloc);
  testing::WriteTextFile(dir / "pairs.txt",
                         "query_360/daytime_360_2/image/a.jpg mapping/daytime_360_1/image/r2.jpg\n"  // 19 m away
                         "query_360/daytime_360_2/image/a.jpg mapping/daytime_360_1/image/r1.jpg\n"  // 3 m
                         "query_360/daytime_360_2/image/b.jpg mapping/daytime_360_1/image/r2.jpg\n"  // 1 m
                         "query_360/daytime_360_2/image/b.jpg mapping/daytime_360_1/image/nope.jpg\n");
  EvalOptions opt;
  opt.pairs = {dir / "pairs.txt"};
  opt.ks = {1, 2};
  const Loc360Scene scene = OpenLoc360Scene(root);
  const EvalReport r = EvaluateScene(scene, results, opt);

  EXPECT_EQ(r.scene, "concourse");
  EXPECT_EQ(r.retrieval_distance_m, 5.0);
  EXPECT_EQ(r.results_files, std::vector<std::string>{"query_360/daytime_360_2.txt"});
  EXPECT_EQ(r.missing_results_files, std::vector<std::string>{"query_pinhole/nighttime_pinhole_1.txt"});
  EXPECT_EQ(r.unknown_results, 1u);
  EXPECT_EQ(r.unknown_references, 1u);
  ASSERT_EQ(r.outcomes.size(), 3u);
  ASSERT_TRUE(r.outcomes[0].error);
  EXPECT_NEAR(r.outcomes[0].error->translation_m, 0.2, 1e-12);
  EXPECT_NEAR(r.outcomes[0].error->rotation_deg, 3.0, 1e-9);
  EXPECT_EQ(r.outcomes[0].retrieved_within, (std::vector<bool>{false, true}));
  EXPECT_EQ(r.outcomes[1].retrieved_within, (std::vector<bool>{true, false}));
  EXPECT_FALSE(r.outcomes[2].error);

  ASSERT_EQ(r.groups.size(), 4u);  // 360 day, 360 all, pinhole night, pinhole all
  const GroupMetrics& day360 = r.groups[0];
  EXPECT_EQ(day360.camera, "360");
  EXPECT_EQ(day360.accuracy, (std::vector<double>{0.5, 1, 1}));  // a is within (0.5 m, 5°) only
  ASSERT_TRUE(day360.retrieval);
  EXPECT_EQ(day360.retrieval->recall, (std::vector<double>{0.5, 1}));
  EXPECT_DOUBLE_EQ(day360.retrieval->precision[1], 0.5);  // (1/2 + 1/2) / 2
  EXPECT_EQ(r.groups[2].camera, "pinhole");
  EXPECT_EQ(r.groups[2].time, "night");
  EXPECT_EQ(r.groups[2].accuracy, (std::vector<double>{0, 0, 0}));
  EXPECT_FALSE(r.groups[2].retrieval);  // no query of the group is in the pairs

  opt.retrieval_distance_m = 0.5;  // now only b's r2 (1 m) is out as well
  EXPECT_EQ(EvaluateScene(scene, results, opt).groups[0].retrieval->recall, (std::vector<double>{0, 0}));
}

// The same estimates written in each results form (hloc, 360Loc txt, 360Loc json) give the same
// errors: the forms round-trip through eval.
TEST(EvaluateScene, ReadsEveryResultsFormAlike) {
  TempDir dir;
  const fs::path root = dir / "atrium";
  MakeScene(root);
  const PoseList est = {{"a.jpg", Pose::FromWorldFromCam(AxisAngleDeg(33, {0.3, 0.4, 0.87}), {1.2, -0.1, 0.05})}, {"b.jpg", At(19, 0.5, 0, 4)}};
  std::vector<QueryOutcome> first;
  for (PoseFormat f : {PoseFormat::Hloc, PoseFormat::Loc360Txt, PoseFormat::Loc360Json}) {
    SCOPED_TRACE(std::string(PoseFormatName(f)));
    const fs::path res = dir / std::string(PoseFormatName(f));
    const std::string file = std::string("query_360/daytime_360_2") + (f == PoseFormat::Loc360Json ? ".json" : ".txt");
    fs::create_directories((res / file).parent_path());
    WritePoses(res / file, est, f);
    EvalOptions opt;
    opt.results_format = f;
    const EvalReport r = EvaluateScene(OpenLoc360Scene(root), res, opt);
    EXPECT_EQ(r.results_files, std::vector<std::string>{file});
    ASSERT_EQ(r.outcomes.size(), 3u);
    ASSERT_TRUE(r.outcomes[0].error && r.outcomes[1].error);
    if (first.empty()) {
      first = r.outcomes;
      EXPECT_NEAR(first[1].error->translation_m, 0.5, 1e-12);
      EXPECT_NEAR(first[1].error->rotation_deg, 4.0, 1e-9);
      continue;
    }
    for (size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR(r.outcomes[i].error->translation_m, first[i].error->translation_m, 1e-12);
      EXPECT_NEAR(r.outcomes[i].error->rotation_deg, first[i].error->rotation_deg, 1e-6);
    }
  }
  // A form named wrongly is an error, not a silent misread (a 360Loc txt read as hloc).
  EvalOptions hloc;
  EXPECT_THROW(EvaluateScene(OpenLoc360Scene(root), dir / "360loc-txt", hloc), std::runtime_error);
}

TEST(EvaluateScene, AMalformedResultsFileIsAnErrorNamingIt) {
  TempDir dir;
  MakeScene(dir / "atrium");
  testing::WriteTextFile(dir / "res/query_360/daytime_360_2.txt", "a.jpg 1 0 0\n");
  try {
    EvaluateScene(OpenLoc360Scene(dir / "atrium"), dir / "res", {});
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("daytime_360_2.txt:1"), std::string::npos) << e.what();
  }
}

TEST(EvalReport, WritesEveryFileAndMetricsJsonReadsBack) {
  TempDir dir;
  MakeScene(dir / "hall");
  WritePoses(dir / "res/query_360/daytime_360_2.txt", {{"a.jpg", At(1.2, 0, 0, 33)}}, PoseFormat::Hloc);
  testing::WriteTextFile(dir / "pairs.txt", "query_360/daytime_360_2/a.jpg mapping/daytime_360_1/r1.jpg\n");
  EvalOptions opt;
  opt.pairs = {dir / "pairs.txt"};
  const EvalReport r = EvaluateScene(OpenLoc360Scene(dir / "hall"), dir / "res", opt);
  WriteEvalReport(r, dir / "report");
  EXPECT_EQ(testing::ListFiles(dir / "report"),
            (std::vector<fs::path>{"accuracy_levels.png", "cumulative_errors.png", "metrics.csv", "metrics.json",
                                   "queries.csv", "table.md"}));

  const MetricsJsonContents back = ParseMetricsJson(testing::ReadTextFile(dir / "report/metrics.json"), "metrics.json");
  EXPECT_EQ(back.scene, "hall");
  EXPECT_EQ(back.retrieval_distance_m, 10.0);
  ASSERT_EQ(back.thresholds.size(), 3u);
  EXPECT_EQ(back.thresholds[2].translation_m, 5.0);
  ASSERT_EQ(back.groups.size(), r.groups.size());
  for (size_t i = 0; i < r.groups.size(); ++i) {
    EXPECT_EQ(back.groups[i].camera, r.groups[i].camera);
    EXPECT_EQ(back.groups[i].time, r.groups[i].time);
    EXPECT_EQ(back.groups[i].queries, r.groups[i].queries);
    EXPECT_EQ(back.groups[i].localized, r.groups[i].localized);
    EXPECT_EQ(back.groups[i].accuracy, r.groups[i].accuracy);
    EXPECT_EQ(back.groups[i].median_translation_m, r.groups[i].median_translation_m);
    EXPECT_EQ(back.groups[i].median_rotation_deg, r.groups[i].median_rotation_deg);
    ASSERT_EQ(bool(back.groups[i].retrieval), bool(r.groups[i].retrieval));
    if (!r.groups[i].retrieval) continue;
    EXPECT_EQ(back.groups[i].retrieval->ks, r.groups[i].retrieval->ks);
    EXPECT_EQ(back.groups[i].retrieval->recall, r.groups[i].retrieval->recall);
    EXPECT_EQ(back.groups[i].retrieval->precision, r.groups[i].retrieval->precision);
  }
  // 360 day: a localized at 0.2 m / 3°, b failed -> median of {0.2, inf} is inf, stored as null.
  EXPECT_EQ(r.groups[0].median_translation_m, kInf);
  EXPECT_NE(testing::ReadTextFile(dir / "report/metrics.json").find("\"median_translation_m\": null"), std::string::npos);
  EXPECT_THROW(ParseMetricsJson("{\"format\": \"other\"}", "m.json"), std::runtime_error);
  EXPECT_THROW(ParseMetricsJson("{", "m.json"), std::runtime_error);

  const std::string table = testing::ReadTextFile(dir / "report/table.md");
  EXPECT_NE(table.find("| 360 | 0.0 / 50.0 / 50.0 | - | 0.0 / 50.0 / 50.0 | 2 (1) | inf / inf | 50.0 | 50.0 | 50.0 |"),
            std::string::npos)
      << table;
  const std::string queries = testing::ReadTextFile(dir / "report/queries.csv");
  EXPECT_NE(queries.find("query_360,daytime_360_2,b.jpg,360,day,0,,\n"), std::string::npos) << queries;
  EXPECT_NE(testing::ReadTextFile(dir / "report/metrics.csv").find("pinhole,night,1,0,0,0,0,inf,inf,,,,,,\n"),
            std::string::npos);

  // The plots: images of the drawn size with the first camera's curve colour (BGR 180,119,31) in them.
  const Image curves = ReadImage(dir / "report/cumulative_errors.png");
  EXPECT_EQ(curves.width, 1000);
  EXPECT_EQ(curves.height, 420);
  size_t curve_pixels = 0;
  for (int y = 0; y < curves.height; ++y)
    for (int x = 0; x < curves.width; ++x)
      curve_pixels += curves.at<uint8_t>(x, y, 0) == 31 && curves.at<uint8_t>(x, y, 1) == 119 && curves.at<uint8_t>(x, y, 2) == 180;
  EXPECT_GT(curve_pixels, 400u);
  const Image bars = ReadImage(dir / "report/accuracy_levels.png");
  EXPECT_EQ(bars.channels, 3);
}

}  // namespace
}  // namespace vircam
