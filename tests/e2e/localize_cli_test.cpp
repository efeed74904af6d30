// `vircam localize` then `vircam eval`, end to end on a tiny scene this test renders itself (there
// is no `vircam synth` yet): a closed box room, 8 × 5 × 10 m, its walls covered in a procedural
// value-noise texture, seen from a 360° reference (an equirect with its exact range map) and from
// 360° and pinhole queries at other poses. Every image is ray-cast on the CPU here, so the ground
// truth is exact.
#include <cmath>
#include <cstdint>
#include <cstdio>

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

}  // namespace
}  // namespace vircam
