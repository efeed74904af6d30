// Cube maps on the command line: a panorama to six face files and back, one dice image, and the
// errors of a face pattern without a cube camera.
#include <gtest/gtest.h>

#include "engine/core/camera.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "host/views/cube_faces.h"
#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::ListFiles;
using testing::RunCommand;
using testing::ShellQuote;

std::string Vircam(const std::string& args) { return testing::VircamCommand(args); }

TEST(CubeCli, SixFacesOutAndBackIn) {
  testing::TempDir dir;
  const auto pano = dir / "pano.png";
  const Camera pano_cam(256, 128, EquirectModel{});
  WriteImage(pano, testing::RenderAnalytic(pano_cam, 3, PixelType::U8));
  std::filesystem::create_directories(dir / "faces");
  auto r = RunCommand(Vircam("remap " + ShellQuote(pano) + " --to cube:32 --interp bilinear --out " +
                             ShellQuote((dir / "faces" / "cube_{face}.png").string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ListFiles(dir / "faces"),
            (std::vector<std::filesystem::path>{"cube_b.png", "cube_d.png", "cube_f.png", "cube_l.png", "cube_r.png",
                                                "cube_u.png"}));
  // The faces are the tiles of the one-image remap (the library's CPU reference).
  const Camera cube(192, 32, CubeModel{});
  const RemapResult ref = RemapCpu(ReadImage(pano), pano_cam, {cube, Mat3::Identity(), Interp::Bilinear});
  const auto ref_faces = SplitCubeFaces(ref.image, cube);
  for (int f = 0; f < 6; ++f) {
    const Image face = ReadImage(dir / "faces" / ("cube_" + std::string(CubeFaceName(f)) + ".png"));
    EXPECT_LE(testing::MaxAbsDiff(face, ref_faces[f]), 1.0) << CubeFaceName(f);
  }
  // Back: six faces -> a dice image -> the panorama again.
  r = RunCommand(Vircam("remap " + ShellQuote((dir / "faces" / "cube_{face}.png").string()) +
                        " --from cube:32 --to cube:32:dice --out " + ShellQuote(dir / "dice.png")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image dice = ReadImage(dir / "dice.png");
  EXPECT_EQ(dice.width, 128);
  EXPECT_EQ(dice.height, 96);
  r = RunCommand(Vircam("remap " + ShellQuote(dir / "dice.png") + " --from cube:32:dice --to equirect:256x128 --out " +
                        ShellQuote(dir / "back.png")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image back = ReadImage(dir / "back.png"), orig = ReadImage(pano);
  // Three resamplings of a smooth image, the last (32-pixel faces to a 256-wide panorama, ~4x
  // minification) low-passed by the default aa, against the point-sampled original: 38.3 dB
  // measured; a face in the wrong place or orientation gives under 20.
  EXPECT_GE(testing::Psnr(back, orig, 255.0), 35.0);
}

TEST(CubeCli, FacePatternsNeedACube) {
  testing::TempDir dir;
  const auto pano = dir / "pano.png";
  WriteImage(pano, testing::RenderAnalytic(Camera(64, 32, EquirectModel{}), 3, PixelType::U8));
  auto r = RunCommand(Vircam("remap " + ShellQuote(pano) + " --to pinhole --out " + ShellQuote((dir / "x_{face}.png").string())));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("writes a cube map's six faces"), std::string::npos) << r.err;
  r = RunCommand(Vircam("remap " + ShellQuote((dir / "y_{face}.png").string()) + " --to pinhole --out " +
                        ShellQuote(dir / "x.png")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("need --from cube"), std::string::npos) << r.err;
  EXPECT_EQ(ListFiles(dir.path()), (std::vector<std::filesystem::path>{"pano.png"}));
}

}  // namespace
}  // namespace vircam
