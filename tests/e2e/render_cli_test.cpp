// `vircam render` end to end: a closed box room written as OBJ here (one white material), an hloc
// pose file, an equirect camera, a sun shining down: with shadows the ceiling shades the floor
// (every pixel ambient only), without them the floor is lit by Lambert's law; depth = the
// analytic plane distances; the CPU reference path gives the same images; resume, a bad pose
// reported while the others are written, bad inputs named in the error.
#include <cmath>

#include <gtest/gtest.h>

#include "engine/core/camera.h"
#include "engine/core/mesh.h"
#include "engine/core/rotation.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::ListFiles;
using testing::RunCommand;
using testing::ShellQuote;

std::string Vircam(const std::string& args) { return testing::VircamCommand(args); }

const Eigen::Vector3d kLo(-2, -1, -3), kHi(3, 1.5, 2);  // y is down: the floor is y = 1.5

uint8_t Srgb8(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  return uint8_t(std::lround(255 * (c <= 0.0031308 ? c * 12.92 : 1.055 * std::pow(c, 1 / 2.4) - 0.055)));
}

class RenderCli : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::WriteObj(dir_ / "room.obj", MakeBox(kLo.cast<float>(), kHi.cast<float>(), 2));
    poses_ = {{"a.jpg", Pose::FromWorldFromCam(Eigen::Quaterniond(RotationFromYawPitchRoll(30, 0, 0)), {0.5, 0.2, -0.4})},
              {"seq/b.jpg", Pose::FromWorldFromCam(Eigen::Quaterniond(RotationFromYawPitchRoll(-70, 20, 5)), {-1, 0, 1})}};
    WritePoses(dir_ / "poses.txt", poses_, PoseFormat::Hloc);
  }
  // The room's range along the pixel's ray and the axis of the wall it hits (1 with d.y > 0: floor).
  static double Range(const Pose& pose, const Eigen::Vector3d& ray_in_cam, int* axis = nullptr, double* dy = nullptr) {
    const Eigen::Vector3d d = pose.world_from_cam().linear() * ray_in_cam, c = pose.center_in_world();
    double t = INFINITY;
    for (int k = 0; k < 3; ++k) {
      const double tk = d[k] > 0 ? (kHi[k] - c[k]) / d[k] : d[k] < 0 ? (kLo[k] - c[k]) / d[k] : INFINITY;
      if (tk < t) {
        t = tk;
        if (axis) *axis = k;
      }
    }
    if (dy) *dy = d.y();
    return t;
  }
  std::string Args(const std::string& out = "out") const {
    return "render --scene " + ShellQuote(dir_ / "room.obj") + " --camera equirect:64x32 --poses " +
           ShellQuote(dir_ / "poses.txt") + " --format hloc --out " + ShellQuote(dir_ / out) +
           " --ambient 0.4 --tone clamp --sun 0,1,0,0.5";
  }
  testing::TempDir dir_;
  PoseList poses_;
};

TEST_F(RenderCli, ShadesByLambertWithAndWithoutShadowsAndWritesTheRaysDepth) {
  auto r = RunCommand(Vircam(Args() + " --depth --mask"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(ListFiles(dir_ / "out"), (std::vector<fs::path>{"a.exr", "a.png", "a_mask.png", "seq/b.exr", "seq/b.png",
                                                            "seq/b_mask.png"}));
  const Camera cam = Camera::Equirect(64, 32);
  const uint8_t ambient = Srgb8(0.4), lit = Srgb8(0.9);
  for (const NamedPose& p : poses_) {
    const std::string stem = (dir_ / "out" / fs::path(p.name).replace_extension()).string();
    const Image rgb = ReadImage(stem + ".png");
    const Image depth = ReadImage(stem + ".exr");
    const Image mask = ReadImage(stem + "_mask.png");
    ASSERT_EQ(rgb.channels, 3);
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 64; ++x) {
        const double want = Range(p.pose, *cam.unproject({x + 0.5, y + 0.5}));
        EXPECT_NEAR(depth.at<float>(x, y, 0), want, 2e-5 * want) << p.name << " " << x << "," << y;
        EXPECT_EQ(mask.at<uint8_t>(x, y, 0), 255);
        // The ceiling shadows the whole floor from the sun: ambient everywhere.
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(rgb.at<uint8_t>(x, y, k), ambient, 1) << p.name << " " << x << "," << y;
      }
  }
  // Without shadows the floor takes the sun straight on (cos 1), walls edge-on (cos 0), the ceiling faces away.
  r = RunCommand(Vircam(Args("noshadow") + " --no-shadows"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const Image rgb = ReadImage(dir_ / "noshadow/a.png");
  int floor = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      int axis = -1;
      double dy = 0;
      Range(poses_[0].pose, *cam.unproject({x + 0.5, y + 0.5}), &axis, &dy);
      const bool on_floor = axis == 1 && dy > 0;
      floor += on_floor;
      EXPECT_NEAR(rgb.at<uint8_t>(x, y, 0), on_floor ? lit : ambient, 1) << x << "," << y;
    }
  EXPECT_GT(floor, 100);
  // The CPU reference path writes the same image.
  r = RunCommand(Vircam(Args("cpu") + " --no-shadows --cpu"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const Image cpu = ReadImage(dir_ / "cpu/a.png");
  EXPECT_LE(testing::MaxAbsDiff(cpu, rgb), 1.0);
  // A rerun resumes: nothing to do.
  r = RunCommand(Vircam(Args() + " --depth --mask"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 written, 2 skipped, 0 failed"), std::string::npos) << r.out;
}

TEST_F(RenderCli, ABadPoseIsReportedAndTheOthersWritten) {
  PoseList poses = poses_;
  poses.push_back({"../escape.jpg", poses_[0].pose});
  WritePoses(dir_ / "poses.txt", poses, PoseFormat::Hloc);
  auto r = RunCommand(Vircam(Args()));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("../escape.jpg"), std::string::npos) << r.err;
  EXPECT_EQ(ListFiles(dir_ / "out"), (std::vector<fs::path>{"a.png", "seq/b.png"}));
}

TEST_F(RenderCli, BadInputsAreClearErrors) {
  testing::WriteTextFile(dir_ / "junk.gltf", "{ not json");
  auto r = RunCommand(Vircam("render --scene " + ShellQuote(dir_ / "junk.gltf") + " --camera equirect:8x4 --poses " +
                             ShellQuote(dir_ / "poses.txt") + " --format hloc --out " + ShellQuote(dir_ / "o")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("junk.gltf"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
  r = RunCommand(Vircam(Args() + " --ambient 1,2"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--ambient"), std::string::npos) << r.err;
  r = RunCommand(Vircam(Args() + " --background 3"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = RunCommand(Vircam("render --scene x.obj"));
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace vircam
