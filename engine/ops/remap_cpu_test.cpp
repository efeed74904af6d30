// The CPU reference remap against analytic images: a smooth function of the ray direction
// rendered into the input camera must come out of the remap as the same function at each output
// ray, for every model pair, with rotations that cross the equirect's seam and poles.
#include <gtest/gtest.h>

#include "engine/core/camera_test_instances.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"

namespace vircam {
namespace {

using testing::Analytic;
using testing::RenderAnalytic;

std::vector<Camera> SmallCameras() { return testing::SmallCameras(2); }

const double kRotations[][3] = {{0, 0, 0}, {180, 0, 0}, {-170, 20, 10}, {30, 89, 0}, {-150, -80, 40}};

// Worst error against the analytic function over the valid output pixels whose input position is
// at least `margin` pixels inside a non-equirect input (clamped borders are not the function).
double WorstAnalyticError(const Camera& in_cam, const Image& in_img, const RemapOutput& out, double margin) {
  RemapResult r = RemapCpu(in_img, in_cam, out);
  double worst = 0;
  int counted = 0;
  for (int y = 0; y < out.camera.height(); ++y)
    for (int x = 0; x < out.camera.width(); ++x) {
      if (!r.mask.at<uint8_t>(x, y, 0)) continue;
      Vec3 ray_in = out.input_from_output * *out.camera.unproject({x + 0.5, y + 0.5});
      if (!in_cam.is_equirect()) {
        Vec2 px = *in_cam.project(ray_in);
        if (px.x() < margin || px.y() < margin || px.x() > in_cam.width() - margin ||
            px.y() > in_cam.height() - margin)
          continue;
        bool all_valid = true;  // every tap of the input must be a valid pixel of the input camera
        for (double dy : {-margin, margin})
          for (double dx : {-margin, margin}) all_valid &= in_cam.unproject(px + Vec2(dx, dy)).has_value();
        if (!all_valid) continue;
      }
      auto want = Analytic(ray_in.normalized(), 1.0);
      for (int c = 0; c < in_img.channels; ++c) worst = std::max(worst, std::abs(r.image.get(x, y, c) - want[c]));
      ++counted;
    }
  EXPECT_GT(counted, 50) << "too few pixels compared: " << in_cam.Describe() << " -> " << out.camera.Describe();
  return worst;
}

TEST(RemapCpu, EquirectToEveryModelMatchesAnalyticFunction) {
  Camera pano(1024, 512, EquirectModel{});
  Image img = RenderAnalytic(pano, 3, PixelType::F32);
  for (const Camera& out_cam : SmallCameras())
    for (const auto& ypr : kRotations)
      for (Interp interp : {Interp::Bilinear, Interp::Bicubic}) {
        RemapOutput out{out_cam, RotationFromYawPitchRoll(ypr[0], ypr[1], ypr[2]), interp};
        // Bilinear on a 1024-wide panorama of a function with |f''| <= ~1: error <= h^2/8 * |f''|,
        // h = 2 pi / 1024, i.e. ~5e-6; bound at 1e-4.
        EXPECT_LT(WorstAnalyticError(pano, img, out, 0), 1e-4)
            << out_cam.Describe() << " ypr " << ypr[0] << "," << ypr[1] << "," << ypr[2] << " " << InterpName(interp);
      }
}

TEST(RemapCpu, CloseUpOfTheSeamAndThePoles) {
  // A narrow pinhole (0.05 degrees per pixel) straight at the poles and the seam: its pixels
  // sample between the panorama's first/last rows and columns and their neighbours across.
  Camera pano(1024, 512, EquirectModel{});
  Image img = RenderAnalytic(pano, 3, PixelType::F32);
  Camera narrow(64, 64, PinholeModel{1200, 1200, 32, 32});
  for (const auto& ypr : {std::array{0.0, 90.0, 0.0}, {0.0, -90.0, 0.0}, {180.0, 0.0, 0.0}, {179.9, 89.9, 30.0}})
    for (Interp interp : {Interp::Bilinear, Interp::Bicubic}) {
      RemapOutput out{narrow, RotationFromYawPitchRoll(ypr[0], ypr[1], ypr[2]), interp};
      EXPECT_LT(WorstAnalyticError(pano, img, out, 0), 1e-4) << ypr[0] << "," << ypr[1] << " " << InterpName(interp);
    }
}

TEST(RemapCpu, EveryModelToEquirectMatchesAnalyticFunction) {
  // Psi^-1: paint camera images back onto the sphere. Inputs are rendered at 4x the small size.
  for (const Camera& small : SmallCameras()) {
    if (small.is_equirect()) continue;
    Camera in_cam = [&] {
      auto m = small.model();
      std::visit([](auto& mm) {
        if constexpr (requires { mm.fx; }) mm.fx *= 4, mm.fy *= 4, mm.cx *= 4, mm.cy *= 4;
      }, m);
      return Camera(small.width() * 4, small.height() * 4, m, small.fov_limit_deg());
    }();
    Image img = RenderAnalytic(in_cam, 3, PixelType::F32);
    for (const auto& ypr : kRotations) {
      RemapOutput out{Camera(256, 128, EquirectModel{}), RotationFromYawPitchRoll(ypr[0], ypr[1], ypr[2]).transpose(),
                      Interp::Bilinear};
      EXPECT_LT(WorstAnalyticError(in_cam, img, out, 2.0), 2e-3) << in_cam.Describe();
    }
  }
}

TEST(RemapCpu, MaskIsWhereTheInputCameraSees) {
  // A pinhole of 90 degrees horizontal painted onto a panorama covers longitudes within +-45
  // degrees at the equator, and nothing behind.
  Camera pin(100, 100, PinholeModel{50, 50, 50, 50});
  Image img(100, 100, 1, PixelType::U8);
  RemapOutput out{Camera(360, 180, EquirectModel{}), Mat3::Identity(), Interp::Bilinear};
  RemapResult r = RemapCpu(img, pin, out);
  EXPECT_EQ(r.mask.at<uint8_t>(180, 90, 0), 255);       // lon 0.5 deg
  EXPECT_EQ(r.mask.at<uint8_t>(180 + 44, 90, 0), 255);  // lon 44.5
  EXPECT_EQ(r.mask.at<uint8_t>(180 + 45, 90, 0), 0);    // lon 45.5
  EXPECT_EQ(r.mask.at<uint8_t>(0, 90, 0), 0);           // behind
  EXPECT_EQ(r.image.at<uint8_t>(0, 90, 0), 0);
}

TEST(RemapCpu, NearestCopiesTheNearestPixel) {
  // Identity equirect -> equirect of the same size hits pixel centres: output == input exactly.
  Camera pano(64, 32, EquirectModel{});
  Image img(64, 32, 3, PixelType::U8);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = std::byte(i * 37 % 251);
  for (Interp interp : {Interp::Nearest, Interp::Bilinear, Interp::Bicubic}) {
    RemapResult r = RemapCpu(img, pano, {pano, Mat3::Identity(), interp});
    EXPECT_EQ(r.image.data, img.data) << InterpName(interp);
  }
  // A half-turn yaw moves column i to column i + 32.
  RemapResult r = RemapCpu(img, pano, {pano, RotationFromYawPitchRoll(180, 0, 0), Interp::Nearest});
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(r.image.at<uint8_t>(x, y, 1), img.at<uint8_t>((x + 32) % 64, y, 1));
}

TEST(RemapCpu, RejectsSizeMismatch) {
  Image img(10, 10, 1, PixelType::U8);
  EXPECT_THROW(RemapCpu(img, Camera(20, 10, EquirectModel{}), {Camera(8, 8, PinholeModel{4, 4, 4, 4})}),
               std::invalid_argument);
}

}  // namespace
}  // namespace vircam
