// Buffers on the real device: upload/download round trips through both paths (direct on mapped
// memory, and staging with vkCmdCopyBuffer), range checks, and the storage-range limit message.
#include "engine/gpu/buffer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/gpu/context.h"
#include "tests/support/gpu_fixture.h"
#include "tests/support/test_support.h"

namespace vircam::gpu {
namespace {

using vircam::testing::RandomBytes;

class BufferTest : public vircam::testing::GpuTest {};

TEST_F(BufferTest, DeviceLocalIsMappedOnUnifiedMemory) {
  Buffer buffer(ctx(), {.size = 1000, .name = "uma"});
  const auto& type = ctx().allocator().memory_properties().memoryTypes[buffer.memory().memory_type()];
  EXPECT_TRUE(type.propertyFlags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  // lavapipe's only memory type is device-local and host-visible: buffers are mapped directly.
  EXPECT_EQ(buffer.mapped() != nullptr,
            (type.propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) != 0);
  EXPECT_EQ(buffer.size(), 1000u);
  EXPECT_EQ(buffer.name(), "uma");
  EXPECT_TRUE(buffer.usage() & VK_BUFFER_USAGE_TRANSFER_DST_BIT);  // added for uploads
}

TEST_F(BufferTest, RoundTripThroughEveryPathAndMemoryUsage) {
  const std::vector<std::byte> data = RandomBytes(100'003, 42);  // not a multiple of 4
  for (MemoryUsage memory : {MemoryUsage::DeviceLocal, MemoryUsage::Upload, MemoryUsage::Readback}) {
    for (TransferPath up : {TransferPath::Auto, TransferPath::Staging}) {
      for (TransferPath down : {TransferPath::Auto, TransferPath::Staging}) {
        SCOPED_TRACE(std::string(ToString(memory)) + " up " + (up == TransferPath::Auto ? "auto" : "staging") +
                     " down " + (down == TransferPath::Auto ? "auto" : "staging"));
        Buffer buffer(ctx(), {.size = data.size(), .memory = memory, .name = "round trip"});
        UploadToBuffer(ctx(), buffer, data, 0, up);
        std::vector<std::byte> back(data.size());
        DownloadFromBuffer(ctx(), buffer, back, 0, down);
        ASSERT_EQ(std::memcmp(back.data(), data.data(), data.size()), 0);
      }
    }
  }
}

TEST_F(BufferTest, StagingUploadReallyGoesThroughTheDevice) {
  // Write through staging, read the mapped bytes directly: equal only if vkCmdCopyBuffer ran.
  Buffer buffer(ctx(), {.size = 4096, .name = "staged"});
  if (buffer.mapped() == nullptr) GTEST_SKIP() << "device-local memory is not host-visible here";
  std::memset(buffer.mapped(), 0, 4096);
  const std::vector<std::byte> data = RandomBytes(4096, 3);
  UploadToBuffer(ctx(), buffer, data, 0, TransferPath::Staging);
  buffer.invalidate();
  EXPECT_EQ(std::memcmp(buffer.mapped(), data.data(), data.size()), 0);
}

TEST_F(BufferTest, PartialRangesAtOffsets) {
  Buffer buffer(ctx(), {.size = 1024, .name = "partial"});
  const std::vector<std::byte> zeros(1024);
  UploadToBuffer(ctx(), buffer, zeros);
  const std::vector<std::byte> data = RandomBytes(100, 9);
  UploadToBuffer(ctx(), buffer, data, 500, TransferPath::Staging);
  std::vector<std::byte> all(1024);
  DownloadFromBuffer(ctx(), buffer, all);
  EXPECT_EQ(std::memcmp(all.data() + 500, data.data(), 100), 0);
  EXPECT_EQ(all[499], std::byte{0});
  EXPECT_EQ(all[600], std::byte{0});
  std::vector<std::byte> middle(100);
  DownloadFromBuffer(ctx(), buffer, middle, 500, TransferPath::Staging);
  EXPECT_EQ(std::memcmp(middle.data(), data.data(), 100), 0);
}

TEST_F(BufferTest, OutOfRangeTransfersAreRefused) {
  Buffer buffer(ctx(), {.size = 64, .name = "small"});
  const std::vector<std::byte> data(65);
  EXPECT_THROW(UploadToBuffer(ctx(), buffer, data), std::out_of_range);
  EXPECT_THROW(UploadToBuffer(ctx(), buffer, std::span(data).first(8), 60), std::out_of_range);
  std::vector<std::byte> back(8);
  EXPECT_THROW(DownloadFromBuffer(ctx(), buffer, back, 57), std::out_of_range);
  try {
    UploadToBuffer(ctx(), buffer, data);
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("\"small\""), std::string::npos) << e.what();
  }
}

TEST_F(BufferTest, MapAsViewsTheBytes) {
  Buffer buffer(ctx(), {.size = 40, .memory = MemoryUsage::Upload, .name = "floats"});
  auto floats = buffer.map_as<float>();
  ASSERT_EQ(floats.size(), 10u);
  floats[3] = 1.5f;
  buffer.flush();
  std::vector<std::byte> back(40);
  DownloadFromBuffer(ctx(), buffer, back, 0, TransferPath::Staging);
  float f = 0;
  std::memcpy(&f, back.data() + 12, 4);
  EXPECT_EQ(f, 1.5f);
}

TEST_F(BufferTest, MoveAssignmentReleasesTheOldBuffer) {
  Buffer a(ctx(), {.size = 256, .name = "a"});
  Buffer b(ctx(), {.size = 512, .name = "b"});
  const VkBuffer b_handle = b.handle();
  const uint32_t before = ctx().allocator().stats().allocation_count;
  a = std::move(b);
  EXPECT_EQ(ctx().allocator().stats().allocation_count, before - 1);
  EXPECT_EQ(a.handle(), b_handle);
  EXPECT_EQ(a.size(), 512u);
  EXPECT_EQ(a.name(), "b");
  EXPECT_EQ(b.handle(), VK_NULL_HANDLE);
  const std::vector<std::byte> data = RandomBytes(512, 5);
  UploadToBuffer(ctx(), a, data, 0, TransferPath::Staging);
  std::vector<std::byte> back(512);
  DownloadFromBuffer(ctx(), a, back, 0, TransferPath::Staging);
  EXPECT_EQ(back, data);
}

TEST_F(BufferTest, ZeroSizeIsRefused) {
  EXPECT_THROW(Buffer(ctx(), {.size = 0, .name = "empty"}), std::invalid_argument);
}

TEST_F(BufferTest, RequireStorageRangeNamesTheNeedAndTheLimit) {
  const uint64_t limit = ctx().info().max_storage_buffer_range;
  EXPECT_NO_THROW(RequireStorageRange(ctx(), limit, "a full-size image"));
  try {
    RequireStorageRange(ctx(), uint64_t{6144} * 3072 * 4 * 2, "a 6144x3072 RGBA f16 image");
    FAIL() << "no error past maxStorageBufferRange";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "a 6144x3072 RGBA f16 image needs a storage buffer of 144 MiB, more than this "
              "device's maxStorageBufferRange (" + FormatMiB(limit) + ")");
  }
}

TEST_F(BufferTest, BuffersLargerThanTheStorageRangeCanExist) {
  // lavapipe: 128 MiB range, but a 129 MiB buffer is fine as long as it is bound in parts.
  const VkDeviceSize size = ctx().info().max_storage_buffer_range + (1 << 20);
  Buffer buffer(ctx(), {.size = size, .name = "bigger than one binding"});
  EXPECT_EQ(buffer.size(), size);
}

// Per-job uniform blocks: each block at a multiple of the device's uniform offset alignment, its
// bytes as given, the padding zero; no blocks still make a (one-stride) buffer.
TEST_F(BufferTest, UniformBlocksSitAtAlignedOffsets) {
  struct Block {
    float a[5];
  };
  const std::vector<Block> blocks = {{{1, 2, 3, 4, 5}}, {{6, 7, 8, 9, 10}}, {{11, 12, 13, 14, 15}}};
  const UniformBlocks u = UploadUniformBlocks(ctx(), std::span<const Block>(blocks), "test blocks");
  const VkDeviceSize align = std::max<VkDeviceSize>(ctx().limits().minUniformBufferOffsetAlignment, 16);
  EXPECT_EQ(u.stride % align, 0u);
  EXPECT_GE(u.stride, sizeof(Block));
  EXPECT_LT(u.stride, sizeof(Block) + align);
  ASSERT_EQ(u.buffer.size(), 3 * u.stride);
  std::vector<std::byte> back(u.buffer.size());
  DownloadFromBuffer(ctx(), u.buffer, back);
  for (size_t i = 0; i < blocks.size(); ++i) {
    EXPECT_EQ(std::memcmp(back.data() + u.offset(i), &blocks[i], sizeof(Block)), 0) << i;
    for (size_t k = sizeof(Block); k < u.stride; ++k) EXPECT_EQ(back[u.offset(i) + k], std::byte{0});
  }
  const UniformBlocks none = UploadUniformBlocks(ctx(), std::span<const Block>(), "no blocks");
  EXPECT_EQ(none.buffer.size(), none.stride);
  const std::byte odd[7] = {};
  EXPECT_THROW(UploadUniformBlocks(ctx(), std::span<const std::byte>(odd), 4, "odd"), std::invalid_argument);
}

}  // namespace
}  // namespace vircam::gpu
