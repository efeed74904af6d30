// VC1 and VC2 image sets against the CPU reference remap, the cube map's geometry, resume and
// per-image failures.
#include "host/views/virtual_views.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera_file.h"
#include "engine/core/rotation.h"
#include "engine/ops/remap_test_util.h"
#include "host/io/image_io.h"
#include "tests/support/gpu_fixture.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

// Pixels (over all channels) differing by more than 1 level.
int Off(const Image& a, const Image& b) {
  int off = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int c = 0; c < a.channels; ++c) off += std::abs(a.get(x, y, c) - b.get(x, y, c)) > 1.0;
  return off;
}

class VirtualViews : public testing::GpuTest {
 protected:
  testing::TempDir dir_;
};

TEST(CubeFaces, CoverTheSphereOnceAndLookWhereTheyAreNamed) {
  const auto faces = CubeFaces(6);
  ASSERT_EQ(faces.size(), 6u);
  const std::map<std::string, Vec3> look = {{"front", {0, 0, 1}}, {"right", {1, 0, 0}}, {"back", {0, 0, -1}},
                                            {"left", {-1, 0, 0}}, {"up", {0, -1, 0}},   {"down", {0, 1, 0}}};
  for (const CubeFace& f : faces) EXPECT_LT((f.reference_from_face * Vec3(0, 0, 1) - look.at(f.name)).norm(), 1e-12) << f.name;
  // Every direction (off the cube's edges) is inside exactly one face's 90° frustum.
  const Camera face = CubeFaceCamera(32);
  for (int i = 0; i < 400; ++i) {
    const double z = -1 + 2 * (i + 0.5) / 400, phi = i * 2.399963;
    const Vec3 d(std::sqrt(1 - z * z) * std::cos(phi), z, std::sqrt(1 - z * z) * std::sin(phi));
    int inside = 0;
    for (const CubeFace& f : faces) {
      const auto px = face.project(f.reference_from_face.transpose() * d);
      inside += px && face.in_image(*px);
    }
    EXPECT_EQ(inside, 1) << d.transpose();
  }
  EXPECT_EQ(CubeFaces(5).size(), 5u);
  EXPECT_EQ(CubeFaces(5).back().name, "up");
  EXPECT_THROW(CubeFaces(4), std::invalid_argument);
}

TEST_F(VirtualViews, Vc1PaintsEachQueryOntoTheSphereWithItsMask) {
  const Camera pin(40, 30, PinholeModel{25, 25, 20, 15});
  testing::WriteTextFile(dir_ / "scene/camera_config/pinhole.yaml", "imgw: 40\nimgh: 30\nfx: 25\nfy: 25\ncx: 20\ncy: 15\n");
  const fs::path seq = dir_ / "scene/query_pinhole/daytime_pinhole_3";
  const Image crop = testing::RenderAnalytic(pin, 3, PixelType::U8);
  WriteImage(seq / "image/a_0.png", crop);
  WriteImage(seq / "image/a_1.png", crop);
  WriteImage(seq / "image/b_0.png", testing::RenderAnalytic(Camera(20, 20, PinholeModel{9, 9, 10, 10}), 3, PixelType::U8));
  testing::WriteTextFile(seq / "camera_pose.json", "{}");
  ViewJobOptions o;
  o.out = dir_ / "vc1";
  o.extension = "png";
  Vc1Options vc1;
  vc1.sphere = Camera::Equirect(64, 32);
  const Loc360Scene scene = OpenLoc360Scene(dir_ / "scene");
  const ViewJobSummary s = RenderVc1(scene, vc1, o, ctx());
  EXPECT_EQ(s.written, 2u);
  EXPECT_EQ(s.failed, 1u);  // b_0 is 20x20, not the camera's 40x30
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_EQ(s.failures[0].file, seq / "image/b_0.png");
  const fs::path out = dir_ / "vc1/query_pinhole/daytime_pinhole_3";
  const RemapResult ref = RemapCpu(crop, pin, {vc1.sphere, Mat3::Identity(), Interp::Bilinear});
  const Image got = ReadImage(out / "image/a_1.png"), mask = ReadImage(out / "mask/a_1.png");
  EXPECT_LE(Off(got, ref.image), 3 * 64 * 32 / 100);  // within 1 level but at the mask's edge
  EXPECT_LE(Off(mask, ref.mask), 64 * 32 / 100);
  EXPECT_EQ(testing::ReadTextFile(out / "camera_pose.json"), "{}");
  EXPECT_FALSE(fs::exists(out / "image/b_0.png"));
  // Resume.
  const ViewJobSummary again = RenderVc1(scene, vc1, o, ctx());
  EXPECT_EQ(again.written, 0u);
  EXPECT_EQ(again.skipped, 2u);
}

TEST_F(VirtualViews, Vc2ExpandsEveryReferenceAndIndexesItsViews) {
  const Camera pano = Camera::Equirect(96, 48);
  const fs::path seq = dir_ / "scene/mapping/daytime_360_0";
  const Image im = testing::RenderAnalytic(pano, 3, PixelType::U8);
  WriteImage(seq / "image/r1.png", im);
  WriteImage(seq / "image/r2.png", im);
  testing::WriteTextFile(seq / "camera_pose.json", "{}");
  ViewJobOptions o;
  o.out = dir_ / "vc2";
  o.extension = "png";
  testing::WriteTextFile(dir_ / "scene/camera_config/fish.yaml",
                         "model: double_sphere\nimgw: 32\nimgh: 32\nfx: 9\nfy: 9\ncx: 16\ncy: 16\nxi: -0.18\nalpha: 0.59\n");
  o.cameras = {"fish"};
  Vc2Options vc2;
  vc2.cube_faces = 5;
  vc2.cube_size = 16;
  vc2.yaws = 2;
  const ViewJobSummary s = RenderVc2(OpenLoc360Scene(dir_ / "scene"), vc2, o, ctx());
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.written, 2u * 7);
  const auto index = nlohmann::json::parse(testing::ReadTextFile(dir_ / "vc2/vc2_index.json"));
  ASSERT_EQ(index["views"].size(), 14u);
  int faces = 0;
  for (const auto& v : index["views"]) {
    EXPECT_TRUE(fs::exists(dir_ / "vc2" / v["view"].get<std::string>())) << v.dump();
    faces += v["camera"] == "cube_face";
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = v["reference_from_view"][i][j].get<double>();
    // Each view equals the reference remap with its indexed camera and rotation.
    const Camera cam = v["camera"] == "cube_face" ? CubeFaceCamera(16) : ReadCameraFile(dir_ / "scene/camera_config/fish.yaml");
    if (v["view"] == "mapping/daytime_360_0/r2/cube_up.png" || v["view"] == "mapping/daytime_360_0/r2/fish_yaw180.png") {
      const RemapResult ref = RemapCpu(im, pano, {cam, r, Interp::Bilinear});
      const Image got = ReadImage(dir_ / "vc2" / v["view"].get<std::string>());
      EXPECT_LE(Off(got, ref.image), 3 * cam.width() * cam.height() / 100) << v.dump();
    }
  }
  EXPECT_EQ(faces, 10);
  EXPECT_EQ(index["views"][0]["reference"], "mapping/daytime_360_0/image/r1.png");
  EXPECT_TRUE(fs::exists(dir_ / "vc2/camera_config/cube_face.yaml"));
  EXPECT_EQ(ReadCameraFile(dir_ / "vc2/camera_config/fish.yaml").width(), 32);
  EXPECT_TRUE(fs::exists(dir_ / "vc2/mapping/daytime_360_0/r1/fish_yaw180.png"));
}

}  // namespace
}  // namespace vircam
