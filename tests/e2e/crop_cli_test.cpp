// `vircam crop SCENE` end to end on a tiny 360Loc-layout scene made here (JPEG frames and crops,
// as in the release): exit 0 and 360Loc's file names; a truncated frame: exit 1, the file named,
// the other frame's crops written, no partial file.
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera.h"
#include "engine/core/rotation.h"
#include "engine/ops/remap_test_util.h"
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

nlohmann::ordered_json Matrix(const Mat3& r) {
  nlohmann::ordered_json m = nlohmann::ordered_json::array();
  for (int i = 0; i < 3; ++i) m.push_back({r(i, 0), r(i, 1), r(i, 2), double(i)});
  m.push_back({0, 0, 0, 1});
  return m;
}

class CropCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path root = dir_.path();
    testing::WriteTextFile(root / "camera_config/pinhole.yaml", "imgw: 48\nimgh: 36\nfx: 30\nfy: 30\ncx: 24\ncy: 18\n");
    const Image pano = testing::RenderAnalytic(Camera::Equirect(128, 64), 3, PixelType::U8);
    nlohmann::ordered_json frames, crops;
    const double yaw[] = {30, -100};
    for (int f = 0; f < 2; ++f) {
      const std::string name = "day_00" + std::to_string(f + 1);
      WriteImage(root / "query_360/daytime_360_1/image" / (name + ".jpg"), pano);
      const Mat3 wf = RotationFromYawPitchRoll(yaw[f], 0, 0);
      frames[name + ".jpg"] = Matrix(wf);
      crops[name + "_0.jpg"] = Matrix(wf * RotationFromYawPitchRoll(60, 10, 0));
      crops[name + "_1.jpg"] = Matrix(wf * RotationFromYawPitchRoll(-90, -5, 0));
    }
    testing::WriteTextFile(root / "query_360/daytime_360_1/camera_pose.json", frames.dump());
    testing::WriteTextFile(root / "query_pinhole/daytime_pinhole_1/camera_pose.json", crops.dump());
  }
  std::vector<fs::path> Crops() const {
    std::vector<fs::path> v;
    for (const fs::path& p : ListFiles(dir_ / "query_pinhole")) v.push_back(p);
    return v;
  }
  testing::TempDir dir_;
};

TEST_F(CropCli, RendersTheCropsUnder360LocNames) {
  auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --cameras pinhole --quality 90"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("query_pinhole/daytime_pinhole_1: 4 crops written, 0 skipped, 0 failed"), std::string::npos)
      << r.out;
  EXPECT_EQ(Crops(), (std::vector<fs::path>{"daytime_pinhole_1/camera_pose.json", "daytime_pinhole_1/image/day_001_0.jpg",
                                            "daytime_pinhole_1/image/day_001_1.jpg", "daytime_pinhole_1/image/day_002_0.jpg",
                                            "daytime_pinhole_1/image/day_002_1.jpg"}));
  const Image crop = ReadImage(dir_ / "query_pinhole/daytime_pinhole_1/image/day_002_1.jpg");
  EXPECT_EQ(crop.width, 48);
  EXPECT_EQ(crop.height, 36);
  // A rerun resumes: nothing to do.
  r = RunCommand(Vircam("crop " + ShellQuote(dir_.path())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 crops written, 4 skipped, 0 failed"), std::string::npos) << r.out;
}

TEST_F(CropCli, TruncatedFrameIsReportedAndTheOthersFinish) {
  const fs::path bad = dir_ / "query_360/daytime_360_1/image/day_001.jpg";
  fs::resize_file(bad, fs::file_size(bad) / 2);
  auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path())));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("2 crops written, 0 skipped, 2 failed"), std::string::npos) << r.out;
  EXPECT_EQ(Crops(), (std::vector<fs::path>{"daytime_pinhole_1/camera_pose.json", "daytime_pinhole_1/image/day_002_0.jpg",
                                            "daytime_pinhole_1/image/day_002_1.jpg"}));
}

// Crops are written into the scene: an image folder that is a symlink leading out of it is refused
// for each crop, by name (docs/reliability.md, "Hostile inputs and faults").
TEST_F(CropCli, ImageFolderLinkedOutOfTheSceneIsRefused) {
  testing::TempDir elsewhere;
  fs::create_symlink(elsewhere.path(), dir_ / "query_pinhole/daytime_pinhole_1/image");
  auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --cameras pinhole"));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("day_001_0.jpg\" leads out of the output folder " + dir_.path().string() + " through the symlink " +
                       (dir_ / "query_pinhole/daytime_pinhole_1/image").string()),
            std::string::npos) << r.err;
  EXPECT_NE(r.out.find("0 crops written, 0 skipped, 4 failed"), std::string::npos) << r.out;
  EXPECT_TRUE(ListFiles(elsewhere.path()).empty());
}

// The file-size limit hit while writing (RLIMIT_FSIZE, SIGXFSZ ignored so the write fails with
// EFBIG): each crop is named, the older complete crops are kept byte for byte, no temp is left,
// exit 1.
TEST_F(CropCli, FileSizeLimitMidWriteKeepsTheOldCropsAndLeavesNoTemp) {
  auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --cameras pinhole"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path images = dir_ / "query_pinhole/daytime_pinhole_1/image";
  std::map<fs::path, std::string> before;
  for (const fs::path& p : ListFiles(images)) before[p] = testing::ReadTextFile(images / p);
  ASSERT_EQ(before.size(), 4u);
  for (const auto& [p, bytes] : before) ASSERT_GT(bytes.size(), 512u) << p;  // past the limit
  r = testing::RunCommandUnderFileSizeLimit(Vircam("crop " + ShellQuote(dir_.path()) + " --cameras pinhole --force"));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  for (const auto& [p, bytes] : before) {
    EXPECT_NE(r.err.find((images / p).string()), std::string::npos) << p << "\n" << r.err;
    EXPECT_EQ(testing::ReadTextFile(images / p), bytes) << p;
  }
  std::vector<fs::path> names;
  for (const auto& [p, bytes] : before) names.push_back(p);
  EXPECT_EQ(ListFiles(images), names) << "no temp or partial file";
}

// A crop whose pose is not a rotation (scaled by 2) is named with the reason; the others finish.
TEST_F(CropCli, NonOrthonormalCropPoseIsReportedAndTheOthersFinish) {
  const fs::path poses = dir_ / "query_pinhole/daytime_pinhole_1/camera_pose.json";
  nlohmann::json j = nlohmann::json::parse(testing::ReadTextFile(poses));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) j["day_001_1.jpg"][r][c] = 2.0 * j["day_001_1.jpg"][r][c].get<double>();
  testing::WriteTextFile(poses, j.dump());
  auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --cameras pinhole"));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("day_001_1"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("3 crops written, 0 skipped, 1 failed"), std::string::npos) << r.out;
}

TEST_F(CropCli, SummaryJsonCountsAndNamesEveryFailure) {
  const fs::path bad = dir_ / "query_360/daytime_360_1/image/day_002.jpg";
  fs::resize_file(bad, fs::file_size(bad) / 2);
  const fs::path summary = dir_ / "out/summary.json";
  auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --summary " + ShellQuote(summary.string())));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const auto j = nlohmann::json::parse(testing::ReadTextFile(summary));
  EXPECT_EQ(j["schema"], "vircam.job.v1");
  EXPECT_EQ(j["command"], "crop");
  EXPECT_EQ(j["ok"], false);
  EXPECT_EQ(j["shard"], "0/1");
  EXPECT_EQ(j["unit"], "crops");
  EXPECT_EQ(j["details"]["frames"]["to_render"], 2);
  EXPECT_EQ(j["details"]["frames"]["read"], 1);
  EXPECT_EQ(j["written"], 2);
  EXPECT_EQ(j["failed"], 2);
  EXPECT_EQ(j["items"], 4);
  ASSERT_EQ(j["failures"].size(), 1u);
  EXPECT_EQ(j["failures"][0]["file"], bad.string());
  EXPECT_EQ(j["failures"][0]["items"], 2);
  EXPECT_NE(j["failures"][0]["reason"].get<std::string>().find("cannot read image"), std::string::npos) << j.dump();
  EXPECT_GT(j["seconds"].get<double>(), 0.0);
  EXPECT_GT(j["details"]["frames_per_second"].get<double>(), 0.0);
  ASSERT_EQ(j["details"]["sequences"].size(), 1u);
  EXPECT_EQ(j["details"]["sequences"][0]["name"], "daytime_pinhole_1");
  // Not a terminal: plain progress lines on stderr.
  EXPECT_NE(r.err.find("vircam crop: 2/2 frames (100%)"), std::string::npos) << r.err;
}

TEST_F(CropCli, BadShardOrMemoryIsAUsageError) {
  for (const char* bad : {"--shard 2/2", "--shard x", "--memory 12Q"}) {
    auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " " + bad));
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "query_pinhole/daytime_pinhole_1/image")) << bad;
  }
}

TEST_F(CropCli, SampleWritesTheSameBytesForTheSameSeed) {
  std::map<fs::path, std::string> first;
  for (const char* out : {"s1", "s2"}) {
    auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --sample 2 --seed 5 --pitch -10,10 --roll 0,0 --out " +
                               ShellQuote((dir_ / out).string())));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::map<fs::path, std::string> tree;
    for (const fs::path& p : ListFiles(dir_ / out)) tree[p] = testing::ReadTextFile(dir_ / out / p);
    EXPECT_EQ(tree.size(), 4u + 3u) << "4 crops, camera_pose.json, camera_pose_hloc.txt, camera_config/pinhole.yaml";
    if (first.empty()) {
      first = tree;
    } else {
      EXPECT_EQ(tree, first);
    }
  }
  EXPECT_TRUE(first.count("query_pinhole/daytime_pinhole_1/image/day_002_1.jpg"));
  EXPECT_TRUE(first.count("camera_config/pinhole.yaml"));
  // The shipped crops are not touched.
  EXPECT_FALSE(fs::exists(dir_ / "query_pinhole/daytime_pinhole_1/image"));
}

TEST_F(CropCli, SampleOptionsWithoutTheirPartnerAreUsageErrors) {
  for (const char* bad : {"--sample 2", "--out x", "--so3", "--sample 2 --out x --pitch 10", "--sample 2 --out x --pitch 50,10",
                          "--sample 2 --out x --cameras nosuch"}) {
    auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " " + bad));
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
  }
}

TEST_F(CropCli, UnknownCameraIsAUsageError) {
  auto r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --cameras fisheye9"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("fisheye9"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pinhole"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace vircam

namespace vircam {
namespace {

// The plain form: a folder of 360° images and an hloc pose file. The crops equal those sampled
// from the same frames in the 360Loc layout (same sequence name, seed and camera: the fisheye1
// preset, since the scene has no camera_config/fisheye1.yaml).
TEST_F(CropCli, SampleFromAPlainFolderEqualsTheSceneForm) {
  const fs::path plain = dir_ / "plain";
  fs::create_directories(plain / "images");
  const PoseList poses = ReadPoses(dir_ / "query_360/daytime_360_1/camera_pose.json", PoseFormat::Loc360Json);
  for (const NamedPose& p : poses) fs::copy_file(dir_ / "query_360/daytime_360_1/image" / p.name, plain / "images" / p.name);
  testing::WriteTextFile(plain / "poses.txt", PosesToText(poses, PoseFormat::Hloc));
  auto r = RunCommand(Vircam("crop --images " + ShellQuote((plain / "images").string()) + " --poses " +
                             ShellQuote((plain / "poses.txt").string()) + " --format hloc --sequence daytime_360_1 --sample 1 "
                             "--cameras fisheye1 --seed 3 --out " + ShellQuote((dir_ / "from_plain").string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(Vircam("crop " + ShellQuote(dir_.path()) + " --sample 1 --cameras fisheye1 --seed 3 --out " +
                        ShellQuote((dir_ / "from_scene").string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"day_001_0.jpg", "day_002_0.jpg"}) {
    const fs::path rel = fs::path("query_fisheye1/daytime_fisheye1_1/image") / f;
    ASSERT_TRUE(fs::exists(dir_ / "from_plain" / rel)) << rel;
    EXPECT_TRUE(testing::ReadTextFile(dir_ / "from_plain" / rel) == testing::ReadTextFile(dir_ / "from_scene" / rel)) << rel;
  }
  // --images without --poses, or without --cameras: usage errors.
  r = RunCommand(Vircam("crop --images " + ShellQuote((plain / "images").string()) + " --sample 1 --cameras pinhole --out x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = RunCommand(Vircam("crop --images " + ShellQuote((plain / "images").string()) + " --poses " +
                        ShellQuote((plain / "poses.txt").string()) + " --sample 1 --out x"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace vircam
