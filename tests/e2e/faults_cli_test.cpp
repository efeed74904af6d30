// Hostile inputs and faults on the CLI (docs/reliability.md, "Hostile inputs and faults"), for the
// subcommands whose output names come from a pose file (depth, render): pose names that would
// leave the output folder (`../`, absolute, through a symlink) are refused by name while the other
// poses are written; an output folder that cannot exist is a clear error; the file-size limit hit
// mid-write (RLIMIT_FSIZE, SIGXFSZ ignored) names the file, keeps the older complete file and
// leaves nothing partial; a glTF scene whose buffer lies outside its folder is refused; a pose
// whose numbers are wrong (NaN, a quaternion that is no rotation) fails alone, by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "engine/core/mesh.h"
#include "engine/core/rotation.h"
#include "host/dataset/pose.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::ListFiles;
using testing::RunCommand;
using testing::ShellQuote;

struct Command {
  const char* name;
  const char* ext;  // the image each pose gets
  const char* extra;
};

class FaultsCli : public ::testing::TestWithParam<Command> {
 protected:
  void SetUp() override {
    const Mesh box = MakeBox(Eigen::Vector3f(-2, -1, -3), Eigen::Vector3f(3, 1.5f, 2), 2);
    std::string obj;
    for (const auto& p : box.positions) obj += "v " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
    for (const auto& t : box.triangles)
      obj += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
    testing::WriteTextFile(dir_ / "room.obj", obj);
  }
  void WritePoseNames(const std::vector<std::string>& names) {
    PoseList poses;
    for (size_t i = 0; i < names.size(); ++i)
      poses.push_back({names[i], Pose::FromWorldFromCam(Eigen::Quaterniond(RotationFromYawPitchRoll(40.0 * double(i), 0, 0)),
                                                        {0.3 * double(i), 0.1, -0.2})});
    WritePoses(dir_ / "poses.txt", poses, PoseFormat::Hloc);
  }
  std::string Args(const fs::path& out, const fs::path& scene = {}) const {
    return std::string(GetParam().name) + " --scene " + ShellQuote(scene.empty() ? dir_ / "room.obj" : scene) +
           " --camera equirect:128x64 --poses " + ShellQuote(dir_ / "poses.txt") + " --format hloc --out " +
           ShellQuote(out) + " " + GetParam().extra;
  }
  testing::TempDir dir_;
};

TEST_P(FaultsCli, OutputNamesThatLeaveTheFolderAreRefusedByName) {
  fs::create_directories(dir_ / "out");
  fs::create_directories(dir_ / "elsewhere");
  fs::create_symlink(dir_ / "elsewhere", dir_ / "out" / "link");
  const std::string absolute = (dir_ / "abs" / "x.jpg").string();
  WritePoseNames({"a.jpg", "../up.jpg", absolute, "link/c.jpg"});
  const auto r = RunCommand(testing::VircamCommand(Args(dir_ / "out")));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("name \"../up.jpg\" is not a relative path inside the output folder"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("name \"" + absolute + "\" is not a relative path inside the output folder"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("leads out of the output folder " + (dir_ / "out").string() + " through the symlink " +
                       (dir_ / "out" / "link").string()), std::string::npos) << r.err;
  // The good pose is written; nothing lands outside.
  for (const fs::path& p : ListFiles(dir_ / "out")) EXPECT_EQ(p.stem(), "a") << p;
  EXPECT_TRUE(fs::exists(dir_ / "out" / (std::string("a.") + GetParam().ext)));
  EXPECT_TRUE(ListFiles(dir_ / "elsewhere").empty());
  EXPECT_FALSE(fs::exists(dir_ / "abs"));
  EXPECT_FALSE(fs::exists(dir_ / (std::string("up.") + GetParam().ext)));
}

TEST_P(FaultsCli, AnOutputFolderThatCannotExistIsAClearError) {
  WritePoseNames({"a.jpg"});
  testing::WriteTextFile(dir_ / "file", "a file, not a folder\n");
  const auto r = RunCommand(testing::VircamCommand(Args(dir_ / "file" / "out")));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find((dir_ / "file" / "out").string()), std::string::npos) << r.err;
  EXPECT_EQ(ListFiles(dir_.path()), (std::vector<fs::path>{"file", "poses.txt", "room.obj"}));
}

TEST_P(FaultsCli, FileSizeLimitMidWriteKeepsTheOldFilesAndLeavesNoTemp) {
  WritePoseNames({"a.jpg", "seq/b.jpg"});
  const fs::path out = dir_ / "out";
  auto r = RunCommand(testing::VircamCommand(Args(out)));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::map<fs::path, std::string> before;
  for (const fs::path& p : ListFiles(out)) before[p] = testing::ReadTextFile(out / p);
  ASSERT_GE(before.size(), 2u);
  r = testing::RunCommandUnderFileSizeLimit(testing::VircamCommand(Args(out) + " --force"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  size_t over = 0;  // files past the limit: each named, each kept whole
  for (const auto& [p, bytes] : before) {
    if (bytes.size() > 512) {
      ++over;
      EXPECT_NE(r.err.find((out / p).string() + ": "), std::string::npos) << p << "\n" << r.err;
    }
    EXPECT_EQ(testing::ReadTextFile(out / p), bytes) << p << ": the older complete file is kept";
  }
  EXPECT_GE(over, 2u) << "the test needs files past the limit";
  std::vector<fs::path> names;
  for (const auto& [p, bytes] : before) names.push_back(p);
  EXPECT_EQ(ListFiles(out), names) << "no temp or partial file";
}

// A pose with a NaN and one whose quaternion is not a rotation (norm 1.8) between good ones: each
// bad pose is named with its line and reason, the good ones are written, exit 1.
TEST_P(FaultsCli, PosesWithWrongNumbersAreNamedAndTheOthersWritten) {
  testing::WriteTextFile(dir_ / "poses.txt", "a.jpg 1 0 0 0 0.1 0.1 -0.2\nb.jpg 1 0 0 0 nan 0 0\n"
                                             "c.jpg 0.9 0.9 0.9 0.9 0 0 0\nd.jpg 1 0 0 0 0.3 0.1 -0.2\n");
  const auto r = RunCommand(testing::VircamCommand(Args(dir_ / "out")));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const std::string poses = (dir_ / "poses.txt").string();
  EXPECT_NE(r.err.find(poses + ": line 2 (\"b.jpg\"): field 6 is not a finite number: \"nan\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(poses + ": line 3 (\"c.jpg\"): quaternion (qw qx qy qz) has norm 1.8, not 1"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("4 poses: 2 written, 0 skipped, 2 failed"), std::string::npos) << r.out;
  std::vector<fs::path> stems;
  for (const fs::path& p : ListFiles(dir_ / "out")) stems.push_back(p.stem());
  stems.erase(std::unique(stems.begin(), stems.end()), stems.end());
  EXPECT_EQ(stems, (std::vector<fs::path>{"a", "d"}));
}

TEST_P(FaultsCli, GltfSceneWithABufferOutsideItsFolderIsRefused) {
  WritePoseNames({"a.jpg"});
  fs::create_directories(dir_ / "scene");
  testing::WriteTextFile(dir_ / "secret.bin", std::string(36, '\0'));
  testing::WriteTextFile(dir_ / "scene" / "s.gltf",
                         R"({"asset": {"version": "2.0"}, "buffers": [{"uri": "../secret.bin", "byteLength": 36}]})");
  const auto r = RunCommand(testing::VircamCommand(Args(dir_ / "out", dir_ / "scene" / "s.gltf")));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find((dir_ / "scene" / "s.gltf").string() + ": refused: buffer URI '../secret.bin' leaves the scene's folder"),
            std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out" / (std::string("a.") + GetParam().ext)));
}

INSTANTIATE_TEST_SUITE_P(PoseCommands, FaultsCli,
                         ::testing::Values(Command{"depth", "exr", ""}, Command{"render", "png", "--ambient 0.4 --tone clamp --depth"}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace vircam
