// Zero-copy outputs (RemapperOptions::import_host_memory): the kernel writes a job's image_into /
// mask_into memory itself where the device can import it, and the bytes are those of the copy
// path; spans it cannot import fall back to the copy; no imported buffer outlives the call.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <memory>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

class RemapImportGpu : public testing::GpuTest {};

struct FreeDeleter {
  void operator()(std::byte* p) const { std::free(p); }
};

TEST_F(RemapImportGpu, OutputsWrittenInPlaceAreTheCopiedBytesAndNoImportOutlivesTheCall) {
  if (ctx().host_import_alignment() == 0) GTEST_SKIP() << ctx().info().name << " cannot import host memory";
  const Camera pano(128, 64, EquirectModel{});
  const Image img = testing::RenderAnalytic(pano, 3, PixelType::U8);
  // 40x30 and 24x24: whole groups of 4 pixels (imported); 13x7: 91 pixels, the kernel writes 92
  // (copied, or it would write past the span).
  const RemapOutput views[] = {{Camera(40, 30, PinholeModel{20, 20, 20, 15}), RotationFromYawPitchRoll(30, 10, 0)},
                               {Camera(24, 24, DoubleSphereModel{7, 7, 12, 12, -0.2, 0.6}), RotationFromYawPitchRoll(-100, 60, 0),
                                Interp::Bicubic},
                               {Camera(13, 7, PinholeModel{6, 6, 6.5, 3.5}), RotationFromYawPitchRoll(170, -20, 0)}};
  // One block of page-aligned memory, the outputs back to back at 16-byte offsets, the first
  // 48 bytes into a page, as a batch array's slices are.
  const size_t page = 4096, bytes = 8 * page;
  std::unique_ptr<std::byte, FreeDeleter> block(static_cast<std::byte*>(std::aligned_alloc(page, bytes)));
  auto run = [&](bool import, size_t* in_place) {
    std::memset(block.get(), 0xCD, bytes);
    RemapperOptions o;
    o.import_host_memory = import;
    Remapper remapper(ctx(), o);
    Remapper::Input in{&img, pano};
    std::vector<Remapper::Job> jobs;
    size_t at = 48;
    for (const RemapOutput& v : views) {
      const size_t n = size_t(v.camera.width()) * v.camera.height();
      Remapper::Job job{0, v, true};
      job.image_into = {block.get() + at, n * 3};
      at += (n * 3 + 15) / 16 * 16;
      job.mask_into = {block.get() + at, n};
      at += (n + 15) / 16 * 16;
      jobs.push_back(job);
    }
    remapper.Run({&in, 1}, jobs);
    EXPECT_EQ(gpu::LiveHostImports(), 0u);
    *in_place = remapper.outputs_written_in_place();
    return std::vector<std::byte>(block.get(), block.get() + bytes);
  };
  size_t in_place = 0, copied = 0;
  const std::vector<std::byte> a = run(true, &in_place), b = run(false, &copied);
  EXPECT_EQ(in_place, 4u);  // the first two views' images and masks
  EXPECT_EQ(copied, 0u);
  EXPECT_EQ(a, b);  // the outputs, and the 0xCD between and around them, untouched
  // And both are what a plain Run returns.
  Remapper plain(ctx());
  size_t at = 48;
  for (const RemapOutput& v : views) {
    const RemapResult r = plain.Run(img, pano, v);
    EXPECT_EQ(0, std::memcmp(a.data() + at, r.image.data.data(), r.image.data.size())) << v.camera.width();
    at += (r.image.data.size() + 15) / 16 * 16;
    EXPECT_EQ(0, std::memcmp(a.data() + at, r.mask.data.data(), r.mask.data.size())) << v.camera.width();
    at += (r.mask.data.size() + 15) / 16 * 16;
  }
  EXPECT_EQ(a[47], std::byte{0xCD});
  EXPECT_EQ(a[at], std::byte{0xCD});
}

TEST_F(RemapImportGpu, ImportHostRefusesMisalignedMemory) {
  const VkDeviceSize a = ctx().host_import_alignment();
  if (a == 0) GTEST_SKIP() << ctx().info().name << " cannot import host memory";
  std::unique_ptr<std::byte, FreeDeleter> block(static_cast<std::byte*>(std::aligned_alloc(a, 4 * a)));
  EXPECT_FALSE(gpu::Buffer::ImportHost(ctx(), block.get() + 16, a, VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT, "x"));
  EXPECT_FALSE(gpu::Buffer::ImportHost(ctx(), block.get(), a + 16, VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT, "x"));
  {
    std::optional<gpu::Buffer> ok = gpu::Buffer::ImportHost(ctx(), block.get(), 2 * a, VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT, "x");
    ASSERT_TRUE(ok);
    EXPECT_TRUE(ok->imported());
    EXPECT_EQ(ok->mapped(), block.get());
    EXPECT_EQ(gpu::LiveHostImports(), 1u);
    gpu::Buffer moved = std::move(*ok);
    ok.reset();
    EXPECT_EQ(gpu::LiveHostImports(), 1u);
  }
  EXPECT_EQ(gpu::LiveHostImports(), 0u);
}

}  // namespace
}  // namespace vircam
