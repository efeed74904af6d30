// `vircam crop` killed with SIGKILL at random moments, several times, then run to the end: the
// outputs are byte-identical to a run that was never interrupted, and at every moment each file
// under an output name is complete (equal to the uninterrupted run's); temp files are the only
// other files a kill leaves, and the next run removes them.
#include <chrono>
#include <map>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera.h"
#include "engine/core/rotation.h"
#include "engine/ops/remap_test_util.h"
#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

nlohmann::ordered_json Matrix(const Mat3& r) {
  nlohmann::ordered_json m = nlohmann::ordered_json::array();
  for (int i = 0; i < 3; ++i) m.push_back({r(i, 0), r(i, 1), r(i, 2), 0.5 * i});
  m.push_back({0, 0, 0, 1});
  return m;
}

// 12 JPEG frames (256x128), a pinhole and a fisheye camera, two crops each per frame.
void MakeScene(const fs::path& root) {
  testing::WriteTextFile(root / "camera_config/pinhole.yaml", "imgw: 96\nimgh: 72\nfx: 60\nfy: 60\ncx: 48\ncy: 36\n");
  testing::WriteTextFile(root / "camera_config/fisheye2.yaml",
                         "model: double_sphere\nimgw: 80\nimgh: 80\nfx: 22\nfy: 22\ncx: 40\ncy: 40\nxi: -0.18\nalpha: 0.59\n");
  Image pano = testing::RenderAnalytic(Camera::Equirect(256, 128), 3, PixelType::U8);
  nlohmann::ordered_json frames, pin, fish;
  for (int f = 0; f < 12; ++f) {
    char name[16];
    std::snprintf(name, sizeof name, "n%03d", f);
    for (size_t i = 0; i < pano.data.size(); i += 97) pano.data[i] = std::byte(uint8_t(f * 20 + i));
    WriteImage(root / "query_360/nighttime_360_2/image" / (std::string(name) + ".jpg"), pano);
    const Mat3 wf = RotationFromYawPitchRoll(25.0 * f, 0, 0);
    frames[std::string(name) + ".jpg"] = Matrix(wf);
    pin[std::string(name) + "_0.jpg"] = Matrix(wf * RotationFromYawPitchRoll(60, 10, 0));
    pin[std::string(name) + "_1.jpg"] = Matrix(wf * RotationFromYawPitchRoll(-90, -5, 3));
    fish[std::string(name) + "_0.jpg"] = Matrix(wf * RotationFromYawPitchRoll(10, 70, 0));
    fish[std::string(name) + "_1.jpg"] = Matrix(wf * RotationFromYawPitchRoll(150, -20, 0));
  }
  testing::WriteTextFile(root / "query_360/nighttime_360_2/camera_pose.json", frames.dump());
  testing::WriteTextFile(root / "query_pinhole/nighttime_pinhole_2/camera_pose.json", pin.dump());
  testing::WriteTextFile(root / "query_fisheye2/nighttime_fisheye2_2/camera_pose.json", fish.dump());
}

// Every file under the crop folders, by path relative to root.
std::map<fs::path, std::string> Outputs(const fs::path& root) {
  std::map<fs::path, std::string> out;
  for (const char* group : {"query_pinhole", "query_fisheye2"})
    for (const fs::path& p : testing::ListFiles(root / group))
      if (p.parent_path().filename() == "image") out[fs::path(group) / p] = testing::ReadTextFile(root / group / p);
  return out;
}

bool IsTemp(const fs::path& p) {
  const std::string f = p.filename().string();
  return f[0] == '.' && f.find(".tmp.") != std::string::npos;
}

std::string CropCommand(const fs::path& root) { return testing::VircamCommand("crop " + testing::ShellQuote(root.string())); }

TEST(CropResume, KilledAtRandomMomentsThenRerunGivesTheSameBytes) {
  testing::TempDir dir;
  const fs::path ref = dir / "ref", run = dir / "run";
  MakeScene(ref);
  fs::copy(ref, run, fs::copy_options::recursive);

  const auto t0 = Clock::now();
  const auto r = testing::RunCommand(CropCommand(ref));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double full = std::chrono::duration<double>(Clock::now() - t0).count();
  const auto want = Outputs(ref);
  ASSERT_EQ(want.size(), 48u);

  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> when(0.05, 0.95);
  int killed_mid_run = 0;
  for (int k = 0; k < 6; ++k) {
    killed_mid_run += testing::RunAndKillAfter(CropCommand(run), when(rng) * full);
    // Whatever is under an output name is complete; the rest are temp files.
    for (const auto& [p, bytes] : Outputs(run)) {
      if (IsTemp(p)) continue;
      ASSERT_TRUE(want.count(p)) << "unexpected file " << p << " after kill " << k;
      EXPECT_EQ(bytes, want.at(p)) << "partial or different " << p << " after kill " << k;
    }
  }
  // A kill after the end is still a try (a loaded machine moves the moments); one must land mid-run.
  EXPECT_GE(killed_mid_run, 1) << "no kill landed while the run was going (full run " << full << " s)";

  const auto rerun = testing::RunCommand(CropCommand(run));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.err;
  const auto got = Outputs(run);
  EXPECT_EQ(got.size(), want.size());
  for (const auto& [p, bytes] : got) {
    EXPECT_FALSE(IsTemp(p)) << "temp file left: " << p;
    ASSERT_TRUE(want.count(p)) << p;
    EXPECT_EQ(bytes, want.at(p)) << p;
  }
}

}  // namespace
}  // namespace vircam
