// `vircam localize` then `vircam eval`, end to end on a tiny scene this test renders itself (there
// is no `vircam synth` yet): a closed box room, 8 × 5 × 10 m, its walls covered in a procedural
// value-noise texture, seen from a 360° reference (an equirect with its exact range map) and from
// 360° and pinhole queries at other poses. Every image is ray-cast on the CPU here, so the ground
// truth is exact.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera.h"
#include "engine/core/camera_file.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuote;
using Vec3 = Eigen::Vector3d;

std::string Vircam(const std::string& args) { return testing::VircamCommand(args); }

const Vec3 kHalf(4, 2.5, 5);  // the room: |x| <= 4, |y| <= 2.5, |z| <= 5

double Hash(int x, int y, int face) {
  uint32_t h = uint32_t(x) * 374761393u + uint32_t(y) * 668265263u + uint32_t(face) * 2246822519u;
  h = (h ^ (h >> 13)) * 1274126177u;
  return double((h ^ (h >> 16)) & 0xffffu) / 65535.0;
}
double ValueNoise(double u, double v, int face) {
  const double fu = std::floor(u), fv = std::floor(v);
  const int x = int(fu), y = int(fv);
  auto s = [](double t) { return t * t * (3 - 2 * t); };
  const double a = s(u - fu), b = s(v - fv);
  return (1 - b) * ((1 - a) * Hash(x, y, face) + a * Hash(x + 1, y, face)) +
         b * ((1 - a) * Hash(x, y + 1, face) + a * Hash(x + 1, y + 1, face));
}

// Range along the unit ray `d` from `o` to the room's walls, and the texture there (0..1).
std::pair<double, double> CastRay(const Vec3& o, const Vec3& d) {
  double t = INFINITY;
  int axis = 0, sign = 0;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) continue;
    const double tk = ((d[k] > 0 ? kHalf[k] : -kHalf[k]) - o[k]) / d[k];
    if (tk > 0 && tk < t) {
      t = tk;
      axis = k;
      sign = d[k] > 0;
    }
  }
  const Vec3 p = o + t * d;
  const double u = p[(axis + 1) % 3], v = p[(axis + 2) % 3];
  const int face = axis * 2 + sign;
  const double tex = 0.55 * ValueNoise(u / 0.09, v / 0.09, face) + 0.45 * ValueNoise(u / 0.035, v / 0.035, face + 11);
  return {t, tex};
}

// The image (and, for references, the range map) a camera at `cam_from_world` sees.
Image Render(const Camera& cam, const Pose& cam_from_world, Image* range) {
  Image img(cam.width(), cam.height(), 1, PixelType::U8);
  if (range) *range = Image(cam.width(), cam.height(), 1, PixelType::F32);
  const Eigen::Matrix3d r_wc = cam_from_world.rotation.conjugate().toRotationMatrix();
  const Vec3 c = cam_from_world.center_in_world();
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const auto ray = cam.unproject(Eigen::Vector2d(x + 0.5, y + 0.5));
      if (!ray) continue;
      const auto [t, tex] = CastRay(c, r_wc * *ray);
      img.at<uint8_t>(x, y, 0) = uint8_t(std::lround(std::clamp(tex, 0.0, 1.0) * 255));
      if (range) range->at<float>(x, y, 0) = float(t);
    }
  return img;
}

Pose At(double yaw_deg, const Vec3& centre) {
  return Pose::FromWorldFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * M_PI / 180, Vec3::UnitY())), centre);
}

class LocalizeCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path s = scene();
    const Camera pano = Camera::Equirect(1024, 512);
    const Pose ref = At(0, Vec3(0, 0, 0));
    Image range;
    WriteImage(s / "mapping/daytime_360_0/image/r0.png", Render(pano, ref, &range));
    WriteImage(s / "mapping/daytime_360_0/depth/r0.exr", range);
    WritePoses(s / "mapping/daytime_360_0/camera_pose.json", {{"r0.png", ref}}, PoseFormat::Loc360Json);

    q360_ = At(25, Vec3(0.6, 0.1, -0.4));
    WriteImage(s / "query_360/daytime_360_1/image/q0.png", Render(pano, q360_, nullptr));
    WritePoses(s / "query_360/daytime_360_1/camera_pose.json", {{"q0.png", q360_}}, PoseFormat::Loc360Json);

    const Camera pin(480, 360, PinholeModel{260, 260, 240, 180});
    fs::create_directories(s / "camera_config");
    WriteCameraFile(s / "camera_config/pinhole.yaml", pin);
    qpin_ = At(-60, Vec3(-0.5, 0.3, 0.7));
    WriteImage(s / "query_pinhole/nighttime_pinhole_1/image/p0.png", Render(pin, qpin_, nullptr));
    WritePoses(s / "query_pinhole/nighttime_pinhole_1/camera_pose.json", {{"p0.png", qpin_}}, PoseFormat::Loc360Json);

    testing::WriteTextFile(dir_ / "pairs.txt",
                           "query_360/daytime_360_1/image/q0.png mapping/daytime_360_0/image/r0.png\n"
                           "query_pinhole/nighttime_pinhole_1/image/p0.png mapping/daytime_360_0/image/r0.png\n");
  }
  fs::path scene() const { return dir_ / "room"; }
  testing::TempDir dir_;
  Pose q360_, qpin_;
};

// tests/hloc/hloc_files.py (h5py, following hloc's writers) with `args`.
testing::RunResult HlocPy(const std::string& args) {
  return RunCommand("/usr/bin/python3 " + ShellQuote(testing::SourceDir() / "tests/hloc/hloc_files.py") + " " + args);
}

double RotationErrorDeg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.rotation.conjugate() * b.rotation).angle() * 180 / M_PI;
}

TEST_F(LocalizeCli, LocalizesEachQueryCameraAndEvalScoresIt) {
  auto r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res") + " --pairs " +
                             ShellQuote(dir_ / "pairs.txt") + " --max-features 1500"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 queries, 2 localized, 0 failed"), std::string::npos) << r.out;
  EXPECT_EQ(testing::ListFiles(dir_ / "res"),
            (std::vector<fs::path>{"360loc/query_360/daytime_360_1.txt", "360loc/query_pinhole/nighttime_pinhole_1.txt",
                                   "query_360/daytime_360_1.log", "query_360/daytime_360_1.txt",
                                   "query_pinhole/nighttime_pinhole_1.log", "query_pinhole/nighttime_pinhole_1.txt"}));
  for (const auto& [file, gt] : {std::pair{"query_360/daytime_360_1.txt", q360_}, {"query_pinhole/nighttime_pinhole_1.txt", qpin_}}) {
    SCOPED_TRACE(file);
    const PoseList est = ReadPoses(dir_ / "res" / file, PoseFormat::Hloc);
    ASSERT_EQ(est.size(), 1u);
    const double dt = (est[0].pose.center_in_world() - gt.center_in_world()).norm();
    const double dr = Eigen::AngleAxisd(gt.rotation.conjugate() * est[0].pose.rotation).angle() * 180 / M_PI;
    EXPECT_LT(dt, 0.05);  // 5 cm and 0.5° in a 10 m room from 1024-pixel panoramas
    EXPECT_LT(dr, 0.5);
    std::printf("%s: %.4f m, %.4f deg\n", file, dt, dr);
  }
  const std::string log = testing::ReadTextFile(dir_ / "res/query_pinhole/nighttime_pinhole_1.log");
  EXPECT_NE(log.find("p0.png 1 "), std::string::npos) << log;
  EXPECT_NE(log.find(" ok\n"), std::string::npos) << log;

  r = RunCommand(Vircam("eval " + ShellQuote(scene()) + " --results " + ShellQuote(dir_ / "res") + " --out " +
                        ShellQuote(dir_ / "report") + " --pairs " + ShellQuote(dir_ / "pairs.txt")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(testing::ReadTextFile(dir_ / "report/metrics.json"));
  for (const auto& g : j["groups"]) EXPECT_EQ(g["accuracy"][0], 1.0) << g.dump();

  // The 360Loc form of the same results (DIR/360loc) scores the same.
  r = RunCommand(Vircam("eval " + ShellQuote(scene()) + " --results " + ShellQuote(dir_ / "res/360loc") + " --format 360loc-txt --out " +
                        ShellQuote(dir_ / "report360")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j360 = nlohmann::json::parse(testing::ReadTextFile(dir_ / "report360/metrics.json"));
  ASSERT_EQ(j360["groups"].size(), j["groups"].size());
  for (size_t i = 0; i < j["groups"].size(); ++i) {
    EXPECT_EQ(j360["groups"][i]["accuracy"], j["groups"][i]["accuracy"]);
    EXPECT_NEAR(j360["groups"][i]["median_translation_m"].get<double>(), j["groups"][i]["median_translation_m"].get<double>(), 1e-9);
  }
}

TEST_F(LocalizeCli, AMissingDepthMapFailsItsQueriesWithTheFileNamed) {
  fs::remove(scene() / "mapping/daytime_360_0/depth/r0.exr");
  const auto r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res") + " --pairs " +
                                   ShellQuote(dir_ / "pairs.txt") + " --cameras pinhole --max-features 1500"));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("1 queries, 0 localized, 1 failed"), std::string::npos) << r.out;
  const std::string log = testing::ReadTextFile(dir_ / "res/query_pinhole/nighttime_pinhole_1.log");
  EXPECT_NE(log.find("r0.exr"), std::string::npos) << log;
  const auto usage = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res") + " --pairs"));
  EXPECT_EQ(usage.exit_code, 2);  // --pairs needs a file
}

// hloc features and matches written with h5py the way hloc writes them, from exact
// correspondences: reference keypoints at pixel centres of the panorama (where its range map is
// exact), query keypoints their exact projections into the pinhole query. With hloc's convention
// read right the pose is exact; the same files with the half-pixel mistake (vircam's coordinates
// stored as hloc's) move it by a tenth of a degree, which the tolerance here does not allow.
TEST_F(LocalizeCli, HlocFilesFromH5pyLocalizeExactlyAndAHalfPixelMistakeDoesNot) {
  const Camera pano = Camera::Equirect(1024, 512);
  const Camera pin(480, 360, PinholeModel{260, 260, 240, 180});
  const Pose ref = At(0, Vec3(0, 0, 0));
  nlohmann::json rk = nlohmann::json::array(), qk = nlohmann::json::array(), m0 = nlohmann::json::array();
  for (int y = 40; y < 472; y += 12)
    for (int x = 0; x < 1024; x += 12) {
      const Eigen::Vector2d u(x + 0.5, y + 0.5);
      const Vec3 ray = *pano.unproject(u);
      const Vec3 p_world = ref.world_from_cam() * (CastRay(ref.center_in_world(), ray).first * ray);
      const Vec3 p_cam = qpin_.cam_from_world() * p_world;
      const auto uq = pin.project(p_cam);
      if (!uq || p_cam.z() < 0.1 || uq->x() < 0 || uq->y() < 0 || uq->x() >= 480 || uq->y() >= 360) continue;
      m0.push_back(int(rk.size()));
      rk.push_back({u.x(), u.y()});
      qk.push_back({uq->x(), uq->y()});
    }
  ASSERT_GT(rk.size(), 100u);
  const std::string q = "query_pinhole/nighttime_pinhole_1/image/p0.png", r = "mapping/daytime_360_0/image/r0.png";
  testing::WriteTextFile(dir_ / "features.json",
                         nlohmann::json{{"images", {{q, {{"keypoints", qk}, {"image_size", {480, 360}}, {"scale", 1.5}}},
                                                    {r, {{"keypoints", rk}, {"image_size", {1024, 512}}, {"scale", 2.0}}}}}}
                             .dump());
  testing::WriteTextFile(dir_ / "matches.json",
                         nlohmann::json{{"pairs", {{{"query", q}, {"reference", r}, {"matches0", m0}, {"reference_keypoints", rk.size()}}}}}.dump());
  double err_deg[2], err_m[2];
  for (int mistake = 0; mistake < 2; ++mistake) {
    SCOPED_TRACE(mistake ? "half-pixel mistake" : "hloc's convention");
    const fs::path f = dir_ / ("f" + std::to_string(mistake) + ".h5"), m = dir_ / "m.h5", out = dir_ / ("res" + std::to_string(mistake));
    auto py = HlocPy("features " + ShellQuote(dir_ / "features.json") + " " + ShellQuote(f) + (mistake ? " --half-pixel-mistake" : ""));
    ASSERT_EQ(py.exit_code, 0) << py.err;
    // Stored the other way round (reference, query), in the older pair key: read as hloc's find_pair does.
    py = HlocPy("matches " + ShellQuote(dir_ / "matches.json") + " " + ShellQuote(m) + " --reverse --old");
    ASSERT_EQ(py.exit_code, 0) << py.err;
    const auto run = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(out) + " --pairs " +
                                       ShellQuote(dir_ / "pairs.txt") + " --cameras pinhole --threshold-px 1 --features " + ShellQuote(f) +
                                       " --matches " + ShellQuote(m)));
    ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
    const PoseList est = ReadPoses(out / "query_pinhole/nighttime_pinhole_1.txt", PoseFormat::Hloc);
    ASSERT_EQ(est.size(), 1u);
    err_m[mistake] = (est[0].pose.center_in_world() - qpin_.center_in_world()).norm();
    err_deg[mistake] = RotationErrorDeg(qpin_, est[0].pose);
    std::printf("%s: %.5f m, %.5f deg\n", mistake ? "half-pixel mistake" : "hloc's convention", err_m[mistake], err_deg[mistake]);
  }
  EXPECT_LT(err_deg[0], 0.01);  // exact correspondences (float32 keypoints): only the solver's rounding
  EXPECT_LT(err_m[0], 0.002);
  EXPECT_GT(err_deg[1], 0.03);  // half a pixel is 0.11 deg in this pinhole, 0.18 deg in the panorama

  // Features of another size of the image (its image_size says so) are refused, named.
  nlohmann::json spec = nlohmann::json::parse(testing::ReadTextFile(dir_ / "features.json"));
  spec["images"][q]["image_size"] = {960, 720};
  testing::WriteTextFile(dir_ / "features_big.json", spec.dump());
  ASSERT_EQ(HlocPy("features " + ShellQuote(dir_ / "features_big.json") + " " + ShellQuote(dir_ / "fbig.h5")).exit_code, 0);
  const auto run = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "resbig") + " --pairs " +
                                     ShellQuote(dir_ / "pairs.txt") + " --cameras pinhole --features " + ShellQuote(dir_ / "fbig.h5") +
                                     " --matches " + ShellQuote(dir_ / "m.h5")));
  EXPECT_EQ(run.exit_code, 1);
  const std::string log = testing::ReadTextFile(dir_ / "resbig/query_pinhole/nighttime_pinhole_1.log");
  EXPECT_NE(log.find("fbig.h5: " + q + "/image_size: 960x720, but the image is 480x360"), std::string::npos) << log;
}

// The results of a run as one hloc results file: written by localize (--hloc-results, names with
// their folders) and by h5py's side as hloc's localize_sfm writes them (file names only, as its
// default), read by eval; both score as the per-sequence folder does.
TEST_F(LocalizeCli, EvalReadsOneHlocResultsFileAndLocalizeWritesOne) {
  // The ground truth itself as hloc writes results: cam_from_world qvec (w x y z) and tvec.
  nlohmann::json poses = nlohmann::json::object();
  for (const auto& [name, p] : {std::pair{"query_360/daytime_360_1/image/q0.png", q360_}, {"query_pinhole/nighttime_pinhole_1/image/p0.png", qpin_}})
    poses[name] = {{"qvec", {p.rotation.w(), p.rotation.x(), p.rotation.y(), p.rotation.z()}},
                   {"tvec", {p.translation.x(), p.translation.y(), p.translation.z()}}};
  testing::WriteTextFile(dir_ / "poses.json", nlohmann::json{{"poses", poses}}.dump());
  for (const std::string flags : {"", "--basename"}) {
    SCOPED_TRACE(flags);
    auto py = HlocPy("results " + ShellQuote(dir_ / "poses.json") + " " + ShellQuote(dir_ / "results.txt") + " " + flags);
    ASSERT_EQ(py.exit_code, 0) << py.err;
    const auto r = RunCommand(Vircam("eval " + ShellQuote(scene()) + " --results " + ShellQuote(dir_ / "results.txt") + " --out " +
                                     ShellQuote(dir_ / ("report" + flags))));
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    const auto j = nlohmann::json::parse(testing::ReadTextFile(dir_ / ("report" + flags) / "metrics.json"));
    for (const auto& g : j["groups"]) {
      EXPECT_EQ(g["accuracy"][0], 1.0) << g.dump();  // world_from_cam read as cam_from_world would be metres off
      EXPECT_LT(g["median_translation_m"].get<double>(), 1e-6) << g.dump();
    }
  }
  // A file name that two sequences share is ambiguous without its folders.
  fs::copy_file(scene() / "query_360/daytime_360_1/image/q0.png", scene() / "query_pinhole/nighttime_pinhole_1/image/q0.png");
  WritePoses(scene() / "query_pinhole/nighttime_pinhole_1/camera_pose.json", {{"p0.png", qpin_}, {"q0.png", qpin_}}, PoseFormat::Loc360Json);
  auto r = RunCommand(Vircam("eval " + ShellQuote(scene()) + " --results " + ShellQuote(dir_ / "results.txt") + " --out " +
                             ShellQuote(dir_ / "report_ambiguous")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("results.txt: q0.png names 2 queries"), std::string::npos) << r.err;
  fs::remove(scene() / "query_pinhole/nighttime_pinhole_1/image/q0.png");
  WritePoses(scene() / "query_pinhole/nighttime_pinhole_1/camera_pose.json", {{"p0.png", qpin_}}, PoseFormat::Loc360Json);

  r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res") + " --pairs " + ShellQuote(dir_ / "pairs.txt") +
                        " --max-features 1500 --hloc-results " + ShellQuote(dir_ / "all.txt")));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const PoseList all = ReadPoses(dir_ / "all.txt", PoseFormat::Hloc);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "query_360/daytime_360_1/image/q0.png");
  EXPECT_EQ(all[1].name, "query_pinhole/nighttime_pinhole_1/image/p0.png");
  EXPECT_EQ(ReadPoses(dir_ / "res/query_360/daytime_360_1.txt", PoseFormat::Hloc)[0].pose.translation, all[0].pose.translation);
  r = RunCommand(Vircam("eval " + ShellQuote(scene()) + " --results " + ShellQuote(dir_ / "all.txt") + " --out " + ShellQuote(dir_ / "r1")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(Vircam("eval " + ShellQuote(scene()) + " --results " + ShellQuote(dir_ / "res") + " --out " + ShellQuote(dir_ / "r2")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadTextFile(dir_ / "r1/queries.csv"), testing::ReadTextFile(dir_ / "r2/queries.csv"));
}

TEST_F(LocalizeCli, PairsNamesResolveFromTheSceneRootOrTheQueryFolderElseTheBadLineIsNamed) {
  // Relative to the query and mapping folders (hloc run on query_360/ and mapping/): accepted, and said.
  testing::WriteTextFile(dir_ / "pairs_folder.txt", "daytime_360_1/image/q0.png daytime_360_0/image/r0.png\n");
  auto r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res") + " --pairs " +
                             ShellQuote(dir_ / "pairs_folder.txt") + " --cameras 360 --max-features 1500"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("relative to the scene root: 0, relative to the query / mapping folder: 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 queries, 1 localized"), std::string::npos) << r.out;
  // A name that resolves by neither rule: exit 1, the line and the rule named, nothing localized silently.
  testing::WriteTextFile(dir_ / "pairs_bad.txt",
                         "query_360/daytime_360_1/image/q0.png mapping/daytime_360_0/image/r0.png\n"
                         "db/query_pinhole/p0.png mapping/daytime_360_0/image/r0.png\n");
  r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res_bad") + " --pairs " +
                        ShellQuote(dir_ / "pairs_bad.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("pairs_bad.txt:2: query db/query_pinhole/p0.png is no query image of"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("names must be relative to the scene root"), std::string::npos) << r.err;
  testing::WriteTextFile(dir_ / "pairs_bad.txt", "query_360/daytime_360_1/image/q0.png mapping/daytime_360_0/image/r9.png\n");
  r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res_bad") + " --pairs " +
                        ShellQuote(dir_ / "pairs_bad.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("pairs_bad.txt:1: reference mapping/daytime_360_0/image/r9.png is no reference image"), std::string::npos) << r.err;
  // Pairs that name none of the queries to run: an error, not an exit 0 with nothing localized.
  testing::WriteTextFile(dir_ / "pairs_other.txt", "query_pinhole/nighttime_pinhole_1/image/p0.png mapping/daytime_360_0/image/r0.png\n");
  r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res_other") + " --pairs " +
                        ShellQuote(dir_ / "pairs_other.txt") + " --cameras 360"));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("pairs_other.txt: none of the 1 query images to localize is in the pairs (1 queries there)"), std::string::npos) << r.err;
}

TEST_F(LocalizeCli, AMissingCameraFileIsNamed) {
  fs::remove(scene() / "camera_config/pinhole.yaml");
  const auto r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res") + " --pairs " +
                                   ShellQuote(dir_ / "pairs.txt") + " --max-features 1500"));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;  // its queries fail, the 360 query is localized
  EXPECT_NE(r.out.find("2 queries, 1 localized, 1 failed"), std::string::npos) << r.out;
  const std::string log = testing::ReadTextFile(dir_ / "res/query_pinhole/nighttime_pinhole_1.log");
  EXPECT_NE(log.find("camera_config/pinhole.yaml: no camera file for query_pinhole/nighttime_pinhole_1"), std::string::npos) << log << r.err;
  // Asked for by name, it is a usage error naming the file.
  const auto usage = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res2") + " --pairs " +
                                       ShellQuote(dir_ / "pairs.txt") + " --cameras pinhole"));
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_NE(usage.err.find("no camera file " + (scene() / "camera_config/pinhole.yaml").string()), std::string::npos) << usage.err;
}

// Reference depth the user names: 16-bit PNG in millimetres (as vircam depth --png-mm writes) and
// NPY written by NumPy (np.save), from the same range map; both localize as the EXR does.
TEST_F(LocalizeCli, ReferenceDepthFromPngMillimetresAndNpy) {
  const Image range = ReadImage(scene() / "mapping/daytime_360_0/depth/r0.exr");
  Image mm(range.width, range.height, 1, PixelType::U16);
  std::string raw(size_t(range.width) * size_t(range.height) * 4, '\0');
  for (int y = 0; y < range.height; ++y)
    for (int x = 0; x < range.width; ++x) {
      const float v = range.at<float>(x, y, 0);
      mm.at<uint16_t>(x, y, 0) = uint16_t(std::lround(v * 1000));
      std::memcpy(raw.data() + (size_t(y) * size_t(range.width) + size_t(x)) * 4, &v, 4);
    }
  WriteImage(dir_ / "depth_png/daytime_360_0/r0.png", mm);
  testing::WriteTextFile(dir_ / "range.f32", raw);
  fs::create_directories(dir_ / "depth_npy");
  auto py = RunCommand("/usr/bin/python3 -c " +
                       ShellQuote("import numpy as np, sys; np.save(sys.argv[2], np.fromfile(sys.argv[1], '<f4').reshape(" +
                                  std::to_string(range.height) + ", " + std::to_string(range.width) + ").astype(np.float64) * 1000)") +
                       " " + ShellQuote(dir_ / "range.f32") + " " + ShellQuote(dir_ / "depth_npy/r0.npy"));
  ASSERT_EQ(py.exit_code, 0) << py.err;
  for (const std::string& opts : {"--depth-dir " + ShellQuote((dir_ / "depth_png").string() + "/{seq}") + " --depth-format png",
                                 "--depth-dir " + ShellQuote(dir_ / "depth_npy") + " --depth-format npy --depth-scale 0.001"}) {
    SCOPED_TRACE(opts);
    const auto r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res") + " --force --pairs " +
                                     ShellQuote(dir_ / "pairs.txt") + " --cameras 360 --max-features 1500 " + opts));
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    const PoseList est = ReadPoses(dir_ / "res/query_360/daytime_360_1.txt", PoseFormat::Hloc);
    ASSERT_EQ(est.size(), 1u);
    EXPECT_LT((est[0].pose.center_in_world() - q360_.center_in_world()).norm(), 0.05);
    EXPECT_LT(RotationErrorDeg(q360_, est[0].pose), 0.5);
  }
  // The wrong format named: the file it looked for, and how to make one.
  const auto r = RunCommand(Vircam("localize " + ShellQuote(scene()) + " --out " + ShellQuote(dir_ / "res3") + " --pairs " +
                                   ShellQuote(dir_ / "pairs.txt") + " --cameras 360 --depth-format npy"));
  EXPECT_EQ(r.exit_code, 1);
  const std::string log = testing::ReadTextFile(dir_ / "res3/query_360/daytime_360_1.log");
  EXPECT_NE(log.find("depth/r0.npy: no depth map. Make the references' depth from the scene mesh: vircam depth --scene MESH --camera 360"),
            std::string::npos) << log;
}

}  // namespace
}  // namespace vircam
