// `vircam depth` end to end: a box room written as OBJ here, an hloc pose file, an equirect
// camera: EXR depth = the analytic plane distances, the PNG in millimetres, the ids, resume, a bad
// pose reported while the others are written, and a bad mesh named in the error.
#include <cmath>
#include <fstream>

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

const Eigen::Vector3d kLo(-2, -1, -3), kHi(3, 1.5, 2);

class DepthCli : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::WriteObj(dir_ / "room.obj", MakeBox(kLo.cast<float>(), kHi.cast<float>(), 2));
    poses_ = {{"a.jpg", Pose::FromWorldFromCam(Eigen::Quaterniond(RotationFromYawPitchRoll(30, 0, 0)), {0.5, 0.2, -0.4})},
              {"seq/b.jpg", Pose::FromWorldFromCam(Eigen::Quaterniond(RotationFromYawPitchRoll(-70, 20, 5)), {-1, 0, 1})}};
    WritePoses(dir_ / "poses.txt", poses_, PoseFormat::Hloc);
  }
  // The room's range along the pixel's ray, in double.
  static double Range(const Pose& pose, const Eigen::Vector3d& ray_in_cam) {
    const Eigen::Vector3d d = pose.world_from_cam().linear() * ray_in_cam, c = pose.center_in_world();
    double t = INFINITY;
    for (int k = 0; k < 3; ++k) {
      if (d[k] > 0) t = std::min(t, (kHi[k] - c[k]) / d[k]);
      if (d[k] < 0) t = std::min(t, (kLo[k] - c[k]) / d[k]);
    }
    return t;
  }
  std::string Args() const {
    return "depth --scene " + ShellQuote(dir_ / "room.obj") + " --camera equirect:64x32 --poses " +
           ShellQuote(dir_ / "poses.txt") + " --format hloc --out " + ShellQuote(dir_ / "out");
  }
  testing::TempDir dir_;
  PoseList poses_;
};

TEST_F(DepthCli, WritesDepthEqualToThePlaneDistances) {
  auto r = RunCommand(Vircam(Args() + " --png-mm --ids --normals"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(ListFiles(dir_ / "out"),
            (std::vector<fs::path>{"a.exr", "a.png", "a_ids.npy", "a_normal.exr", "seq/b.exr", "seq/b.png",
                                   "seq/b_ids.npy", "seq/b_normal.exr"}));
  const Camera cam = Camera::Equirect(64, 32);
  for (const NamedPose& p : poses_) {
    const std::string stem = (dir_ / "out" / fs::path(p.name).replace_extension()).string();
    const Image depth = ReadImage(stem + ".exr");
    const Image mm = ReadImage(stem + ".png");
    ASSERT_EQ(depth.type, PixelType::F32);
    ASSERT_EQ(depth.channels, 1);
    ASSERT_EQ(mm.type, PixelType::U16);
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 64; ++x) {
        const double want = Range(p.pose, *cam.unproject({x + 0.5, y + 0.5}));
        const float got = depth.at<float>(x, y, 0);
        EXPECT_NEAR(got, want, 2e-5 * want) << p.name << " " << x << "," << y;
        EXPECT_EQ(mm.at<uint16_t>(x, y, 0), uint16_t(std::lround(double(got) * 1000))) << p.name;
      }
    const std::string npy = testing::ReadTextFile(stem + "_ids.npy");
    ASSERT_EQ(npy.size(), 128 + 64 * 32 * 4u);  // the header is padded to 128 bytes
    EXPECT_EQ(npy.substr(0, 6), "\x93NUMPY");
    EXPECT_NE(npy.find("'shape': (32, 64)"), std::string::npos);
  }
  // A rerun resumes: nothing to do.
  r = RunCommand(Vircam(Args() + " --png-mm --ids --normals"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 written, 2 skipped, 0 failed"), std::string::npos) << r.out;
  // z-depth, forced.
  r = RunCommand(Vircam(Args() + " --kind z --force"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image z = ReadImage(dir_ / "out/a.exr");
  const Eigen::Vector3d ray = *cam.unproject({40.5, 10.5});
  EXPECT_NEAR(z.at<float>(40, 10, 0), Range(poses_[0].pose, ray) * ray.z(), 1e-4);
}

TEST_F(DepthCli, ABadPoseIsReportedAndTheOthersWritten) {
  PoseList poses = poses_;
  poses.push_back({"../escape.jpg", poses_[0].pose});
  WritePoses(dir_ / "poses.txt", poses, PoseFormat::Hloc);
  auto r = RunCommand(Vircam(Args()));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("../escape.jpg"), std::string::npos) << r.err;
  EXPECT_EQ(ListFiles(dir_ / "out"), (std::vector<fs::path>{"a.exr", "seq/b.exr"}));
}

TEST_F(DepthCli, BadInputsAreClearErrors) {
  testing::WriteTextFile(dir_ / "junk.ply", "ply\nformat ascii 1.0\nelement vertex 2\nend_header\n1 2\n");
  auto r = RunCommand(Vircam("depth --scene " + ShellQuote(dir_ / "junk.ply") + " --camera equirect:8x4 --poses " +
                             ShellQuote(dir_ / "poses.txt") + " --format hloc --out " + ShellQuote(dir_ / "o")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("junk.ply"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
  r = RunCommand(Vircam("depth --scene " + ShellQuote(dir_ / "room.obj") + " --camera equirect:8x4 --poses " +
                        ShellQuote(dir_ / "poses.txt") + " --format 360loc --out " + ShellQuote(dir_ / "o")));
  EXPECT_EQ(r.exit_code, 1);  // an hloc file read as 360Loc txt: its quaternion check fails
  EXPECT_NE(r.err.find("poses.txt"), std::string::npos) << r.err;
  r = RunCommand(Vircam("depth --scene x.obj"));
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace vircam
