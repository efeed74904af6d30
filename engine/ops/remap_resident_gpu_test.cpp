// Resident inputs: an image uploaded once gives the same bytes as one uploaded by each Run, over
// several calls; bad inputs are refused before any GPU work.
#include <gtest/gtest.h>

#include <cstring>

#include "engine/gpu/buffer.h"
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

// Pixels written in place (UploadWith, as a decoder does) give Upload's bytes for every format;
// 8-bit RGB's fourth byte is filled with garbage, which the kernel must never read.
TEST_F(RemapResidentGpu, UploadWithGivesUploadsBytesForEveryFormat) {
  Remapper remapper(ctx());
  Camera pano(96, 48, EquirectModel{});
  const RemapOutput out{Camera(40, 30, PinholeModel{20, 20, 20, 15}), RotationFromYawPitchRoll(30, 10, 0)};
  const RemapOutput aa{Camera(24, 18, PinholeModel{6, 6, 12, 9}), RotationFromYawPitchRoll(-60, 5, 0), Interp::Aa};
  // Auto writes lavapipe's mapped device memory; Staging the pinned staging buffer a device
  // without host-visible memory is given.
  for (gpu::TransferPath path : {gpu::TransferPath::Auto, gpu::TransferPath::Staging})
  for (PixelType type : {PixelType::U8, PixelType::U16, PixelType::F32})
    for (int c = 1; c <= 4; ++c) {
      const Image img = testing::RenderAnalytic(pano, c, type);
      size_t stride = 0, row = 0;
      Remapper::ResidentImage in_place =
          Remapper::UploadWith(ctx(), img.width, img.height, c, type, [&](const Remapper::InputPixels& p) {
            stride = p.pixel_stride;
            row = p.row_stride;
            const size_t px = size_t(c) * BytesPerChannel(type);
            for (int y = 0; y < img.height; ++y)
              for (int x = 0; x < img.width; ++x) {
                std::byte* dst = p.data + size_t(y) * p.row_stride + size_t(x) * p.pixel_stride;
                std::memcpy(dst, img.data.data() + size_t(y) * img.row_bytes() + size_t(x) * px, px);
                for (size_t k = px; k < p.pixel_stride; ++k) dst[k] = std::byte{0xFF};
              }
          }, path);
      EXPECT_EQ(stride, c == 3 && type == PixelType::U8 ? 4u : size_t(c) * BytesPerChannel(type)) << c << " " << PixelTypeName(type);
      EXPECT_EQ(row, stride * size_t(img.width));
      for (const RemapOutput& o : {out, aa}) {
        Remapper::Input by_upload{&img, pano};
        Remapper::Input by_write{nullptr, pano, &in_place};
        Remapper::Job job{0, o};
        auto a = remapper.Run({&by_upload, 1}, {&job, 1});
        auto b = remapper.Run({&by_write, 1}, {&job, 1});
        EXPECT_EQ(a[0].image.data, b[0].image.data) << c << " " << PixelTypeName(type) << " " << InterpName(o.interp)
                                                     << (path == gpu::TransferPath::Staging ? " staged" : "");
        EXPECT_EQ(a[0].mask.data, b[0].mask.data);
      }
    }
  EXPECT_THROW(Remapper::UploadWith(ctx(), 0, 4, 3, PixelType::U8, [](const Remapper::InputPixels&) {}), std::invalid_argument);
  EXPECT_THROW(Remapper::UploadWith(ctx(), 4, 4, 3, PixelType::U8, [](const Remapper::InputPixels&) { throw std::runtime_error("decoder"); }),
               std::runtime_error);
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
