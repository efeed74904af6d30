// vircam remap's filters end to end: the default (aa) and --interp lanczos3 against the library's
// CPU reference, and the default being aa.
#include <gtest/gtest.h>

#include "engine/core/camera.h"
#include "engine/core/rotation.h"
#include "engine/ops/remap.h"
#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::RunCommand;
using testing::ShellQuote;

std::string Vircam(const std::string& args) { return testing::VircamCommand(args); }

class RemapFilterCli : public ::testing::Test {
 protected:
  void SetUp() override {
    pano_ = dir_ / "pano.png";
    // Fine stripes: what a minified crop must filter.
    Image img(256, 128, 1, PixelType::U8);
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 256; ++x) img.at<uint8_t>(x, y, 0) = uint8_t(((x / 2 + y / 3) % 2) ? 220 : 30);
    WriteImage(pano_, img);
    testing::WriteTextFile(dir_ / "small.yaml", "model: pinhole\nimgw: 40\nimgh: 30\nfx: 12\nfy: 12\ncx: 20\ncy: 15\n");
  }
  testing::TempDir dir_;
  std::filesystem::path pano_;
};

TEST_F(RemapFilterCli, DefaultIsAaAndLanczos3IsOffered) {
  const Camera pano = Camera::Equirect(256, 128);
  const Camera small(40, 30, PinholeModel{12, 12, 20, 15});
  const Image input = ReadImage(pano_);
  for (const std::string interp : {"", "aa", "lanczos3"}) {
    auto out = dir_ / ("out_" + interp + ".png");
    auto r = RunCommand(Vircam("remap " + ShellQuote(pano_) + " --to " + ShellQuote(dir_ / "small.yaml") +
                               " --rotate 20,30,0 " + (interp.empty() ? "" : "--interp " + interp) + " --out " +
                               ShellQuote(out)));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Interp want = interp == "lanczos3" ? Interp::Lanczos3 : Interp::Aa;
    RemapResult ref = RemapCpu(input, pano, {small, RotationFromYawPitchRoll(20, 30, 0), want});
    // GPU float vs CPU double: within 1 level but where a float difference moved an aa probe.
    const Image got = ReadImage(out);
    size_t over = 0;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) over += std::abs(got.get(x, y, 0) - ref.image.get(x, y, 0)) > 1.0f;
    EXPECT_LE(over, size_t(12)) << "--interp " << interp;  // 1% of the pixels
  }
}

}  // namespace
}  // namespace vircam
