// `vircam vc1` / `vircam vc2` end to end on tiny scenes: outputs where docs/cli.md says, a rerun
// resumes, bad options are usage errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera.h"
#include "engine/ops/remap_test_util.h"
#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuote;

std::string Vircam(const std::string& args) { return testing::VircamCommand(args); }

TEST(VcCli, Vc1AndVc2WriteTheirSetsAndResume) {
  testing::TempDir dir;
  const fs::path scene = dir / "scene";
  testing::WriteTextFile(scene / "camera_config/pinhole.yaml", "imgw: 40\nimgh: 30\nfx: 25\nfy: 25\ncx: 20\ncy: 15\n");
  WriteImage(scene / "query_pinhole/daytime_pinhole_0/image/q_0.jpg",
             testing::RenderAnalytic(Camera(40, 30, PinholeModel{25, 25, 20, 15}), 3, PixelType::U8));
  testing::WriteTextFile(scene / "query_pinhole/daytime_pinhole_0/camera_pose.json", "{}");
  WriteImage(scene / "mapping/daytime_360_0/image/r.jpg", testing::RenderAnalytic(Camera::Equirect(96, 48), 3, PixelType::U8));
  testing::WriteTextFile(scene / "mapping/daytime_360_0/camera_pose.json", "{}");

  auto r = RunCommand(Vircam("vc1 " + ShellQuote(scene.string()) + " --to equirect:64x32 --out " + ShellQuote((dir / "vc1").string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image eq = ReadImage(dir / "vc1/query_pinhole/daytime_pinhole_0/image/q_0.jpg");
  EXPECT_EQ(eq.width, 64);
  EXPECT_EQ(ReadImage(dir / "vc1/query_pinhole/daytime_pinhole_0/mask/q_0.png").channels, 1);

  const std::string vc2 = "vc2 " + ShellQuote(scene.string()) + " --faces 5 --face-size 16 --out " + ShellQuote((dir / "vc2").string()) +
                          " --summary " + ShellQuote((dir / "s.json").string());
  r = RunCommand(Vircam(vc2));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(testing::ReadTextFile(dir / "vc2/vc2_index.json"))["views"].size(), 5u);
  EXPECT_EQ(nlohmann::json::parse(testing::ReadTextFile(dir / "s.json"))["written"], 5);
  r = RunCommand(Vircam(vc2));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(testing::ReadTextFile(dir / "s.json"))["skipped"], 5);

  for (const std::string& bad : {"vc2 " + ShellQuote(scene.string()) + " --faces 4 --out x",
                                "vc2 " + ShellQuote(scene.string()) + " --cameras nosuch --out x",
                                "vc1 " + ShellQuote(scene.string()) + " --to nosuch --out x", "vc1 " + ShellQuote(scene.string())}) {
    r = RunCommand(Vircam(bad));
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
  }
}

}  // namespace
}  // namespace vircam
