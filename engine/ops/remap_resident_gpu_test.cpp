// Resident inputs: an image uploaded once gives the same bytes as one uploaded by each Run, over
// several calls; bad inputs are refused before any GPU work.
#include <gtest/gtest.h>

#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

class RemapResidentGpu : public testing::GpuTest {};

TEST_F(RemapResidentGpu, SameBytesAsUploadingEachCall) {
  Remapper remapper(ctx());
  Camera pano(128, 64, EquirectModel{});
  Image img = testing::RenderAnalytic(pano, 3, PixelType::U8);
  Remapper::ResidentImage resident = remapper.Upload(img);
  EXPECT_EQ(resident.width(), 128);
  EXPECT_EQ(resident.channels(), 3);
  for (double yaw : {0.0, 120.0, -170.0}) {
    RemapOutput out{Camera(40, 30, PinholeModel{20, 20, 20, 15}), RotationFromYawPitchRoll(yaw, 10, 0)};
    Remapper::Input by_upload{&img, pano};
    Remapper::Input by_resident{nullptr, pano, &resident};
    Remapper::Job job{0, out};
    auto a = remapper.Run({&by_upload, 1}, {&job, 1});
    auto b = remapper.Run({&by_resident, 1}, {&job, 1});
    EXPECT_EQ(a[0].image.data, b[0].image.data) << yaw;
    EXPECT_EQ(a[0].mask.data, b[0].mask.data) << yaw;
  }
}

TEST_F(RemapResidentGpu, BadInputsAreRefused) {
  Remapper remapper(ctx());
  Image img(64, 32, 1, PixelType::U8);
  Remapper::ResidentImage resident = remapper.Upload(img);
  Remapper::Job job{0, {Camera(8, 8, PinholeModel{4, 4, 4, 4})}};
  Remapper::Input both{&img, Camera(64, 32, EquirectModel{}), &resident};
  EXPECT_THROW(remapper.Run({&both, 1}, {&job, 1}), std::invalid_argument);
  Remapper::Input neither{nullptr, Camera(64, 32, EquirectModel{})};
  EXPECT_THROW(remapper.Run({&neither, 1}, {&job, 1}), std::invalid_argument);
  Remapper::Input wrong_size{nullptr, Camera(128, 64, EquirectModel{}), &resident};
  EXPECT_THROW(remapper.Run({&wrong_size, 1}, {&job, 1}), std::invalid_argument);
  Remapper::Job bad_index{3, job.output};
  Remapper::Input ok{nullptr, Camera(64, 32, EquirectModel{}), &resident};
  EXPECT_THROW(remapper.Run({&ok, 1}, {&bad_index, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
