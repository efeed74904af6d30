// The cube-map camera against analytic rays: face centres on the axes, faces meeting edge to edge
// on the sphere, round trips, the dice's empty tiles, specs and camera files.
#include <gtest/gtest.h>

#include "engine/core/camera.h"
#include "engine/core/camera_file.h"

namespace vircam {
namespace {

Camera Cube(int s, CubeLayout layout) {
  return layout == CubeLayout::Dice ? Camera(4 * s, 3 * s, CubeModel{CubeLayout::Dice}) : Camera(6 * s, s, CubeModel{});
}

TEST(CubeCamera, FaceCentresLookAlongTheAxes) {
  const Vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}};  // r l u d f b
  for (CubeLayout layout : {CubeLayout::Horizon, CubeLayout::Dice}) {
    const int s = 16;
    const Camera cam = Cube(s, layout);
    for (int f = 0; f < 6; ++f) {
      const auto [col, row] = CubeFaceTile(layout, f);
      const Vec2 centre((col + 0.5) * s, (row + 0.5) * s);
      auto ray = cam.unproject(centre);
      ASSERT_TRUE(ray) << CubeFaceName(f);
      EXPECT_NEAR((*ray - axes[f]).norm(), 0, 1e-12) << CubeFaceName(f);
      auto px = cam.project(axes[f] * 3.0);
      ASSERT_TRUE(px);
      EXPECT_NEAR((*px - centre).norm(), 0, 1e-9) << CubeFaceName(f);
      // Each face spans 90 degrees: its edge midpoints are 45 degrees off its axis.
      auto edge = cam.unproject(centre + Vec2(s / 2.0 - 1e-12, 0));
      EXPECT_NEAR(std::acos(edge->dot(axes[f])), M_PI / 4, 1e-9);
    }
  }
}

// Neighbouring faces on the sphere meet: the front's right edge is the right face's left edge, the
// dice's up face sits on the front's top edge, the ring wraps from back to left.
TEST(CubeCamera, FacesMeetEdgeToEdge) {
  const int s = 32;
  const Camera dice = Cube(s, CubeLayout::Dice);
  const double e = 1e-9;
  for (double t : {0.1, 0.5, 0.93}) {
    auto a = dice.unproject({2 * s - e, s + t * s}), b = dice.unproject({2 * s + e, s + t * s});  // f | r
    EXPECT_NEAR((*a - *b).norm(), 0, 1e-7);
    a = dice.unproject({s + t * s, s - e}), b = dice.unproject({s + t * s, s + e});  // u over f
    EXPECT_NEAR((*a - *b).norm(), 0, 1e-7);
    a = dice.unproject({s + t * s, 2 * s - e}), b = dice.unproject({s + t * s, 2 * s + e});  // f over d
    EXPECT_NEAR((*a - *b).norm(), 0, 1e-7);
    a = dice.unproject({4 * s - e, s + t * s}), b = dice.unproject({e, s + t * s});  // b wraps to l
    EXPECT_NEAR((*a - *b).norm(), 0, 1e-7);
  }
}

TEST(CubeCamera, RoundTripsAndEmptyDiceTiles) {
  for (CubeLayout layout : {CubeLayout::Horizon, CubeLayout::Dice}) {
    const Camera cam = Cube(12, layout);
    int valid = 0;
    for (int y = 0; y < cam.height(); ++y)
      for (int x = 0; x < cam.width(); ++x) {
        const Vec2 px(x + 0.5, y + 0.5);
        auto ray = cam.unproject(px);
        if (!ray) continue;
        ++valid;
        EXPECT_NEAR(ray->norm(), 1, 1e-12);
        auto back = cam.project(*ray);
        ASSERT_TRUE(back);
        EXPECT_NEAR((*back - px).norm(), 0, 1e-9) << x << "," << y;
      }
    EXPECT_EQ(valid, 6 * 12 * 12);  // every face pixel, no dice filler
  }
  // Any ray lands on a face and comes back.
  const Camera cam = Cube(64, CubeLayout::Dice);
  for (int i = 0; i < 500; ++i) {
    const Vec3 d = Vec3(std::sin(i * 1.7), std::cos(i * 0.9), std::sin(i * 0.31 + 2)).normalized();
    auto px = cam.project(d);
    ASSERT_TRUE(px);
    auto ray = cam.unproject(*px);
    ASSERT_TRUE(ray);
    EXPECT_NEAR((*ray - d).norm(), 0, 1e-9);
  }
  EXPECT_FALSE(cam.project(Vec3::Zero()));
}

TEST(CubeCamera, SpecsFilesAndBadSizes) {
  EXPECT_EQ(ResolveCamera("cube:16"), Camera(96, 16, CubeModel{}));
  EXPECT_EQ(ResolveCamera("cube:16:dice"), Camera(64, 48, CubeModel{CubeLayout::Dice}));
  EXPECT_EQ(ResolveCamera("cube:16:horizon"), Camera(96, 16, CubeModel{}));
  for (const char* bad : {"cube:", "cube:0", "cube:16:cross", "cube:x"}) EXPECT_THROW(ResolveCamera(bad), std::runtime_error) << bad;
  const Camera dice(64, 48, CubeModel{CubeLayout::Dice});
  EXPECT_EQ(CameraFromYaml(CameraToYaml(dice), "t"), dice);
  EXPECT_EQ(CameraFromJson(CameraToJson(dice), "t"), dice);
  EXPECT_EQ(CameraFromYaml("model: cube\nimgw: 600\nimgh: 100\n", "t"), Camera(600, 100, CubeModel{}));
  try {
    CameraFromYaml("model: cube\nimgw: 600\nimgh: 120\n", "cams/c.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cams/c.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("6 x 1 (horizon) or 4 x 3 (dice)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Camera(64, 48, CubeModel{CubeLayout::Horizon}), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
