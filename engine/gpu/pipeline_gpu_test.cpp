// Compute pipelines end to end with the test_fill kernel (shaders/test_fill.comp:
// data[i] = i * push.k + kOffset for i < push.count): dispatch, push constants, specialization
// constants, sub-range bindings, descriptor arenas, shader lookup and the argument checks.
#include "engine/gpu/pipeline.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/shaders.h"
#include "tests/support/gpu_fixture.h"

namespace vircam::gpu {
namespace {

struct FillPush {
  uint32_t count;
  uint32_t k;
};
static_assert(sizeof(FillPush) == 8);

class PipelineTest : public vircam::testing::GpuTest {
 protected:
  ComputePipeline Fill(uint32_t offset) {
    return ComputePipeline(ctx(), {.spirv = FindShader("test_fill"),
                                   .storage_buffers = 1,
                                   .push_constant_bytes = sizeof(FillPush),
                                   .specialization = {{0, offset}},
                                   .name = "test_fill"});
  }
  std::vector<uint32_t> Download(const Buffer& buffer) {
    std::vector<uint32_t> words(buffer.size() / 4);
    DownloadFromBuffer(ctx(), buffer, std::as_writable_bytes(std::span(words)));
    return words;
  }
};

TEST_F(PipelineTest, FillWithPushAndSpecializationConstants) {
  constexpr uint32_t kCount = 1000;  // not a multiple of the workgroup size (64)
  const ComputePipeline fill = Fill(7);
  Buffer buffer(ctx(), {.size = (kCount + 24) * 4, .name = "fill"});
  const std::vector<uint32_t> sentinel(kCount + 24, 0xDEADBEEF);
  UploadToBuffer(ctx(), buffer, std::as_bytes(std::span(sentinel)));
  DescriptorArena arena(ctx());
  DescriptorSet set = arena.Allocate(fill);
  set.Bind(0, buffer);
  ctx().Submit([&](VkCommandBuffer cmd) {
    Dispatch(cmd, fill, set, FillPush{kCount, 3}, DivUp(kCount, 64), 1, 1);
    ComputeToHostBarrier(cmd);
  });
  const std::vector<uint32_t> words = Download(buffer);
  for (uint32_t i = 0; i < kCount; ++i) ASSERT_EQ(words[i], i * 3 + 7) << "at " << i;
  for (uint32_t i = kCount; i < words.size(); ++i) ASSERT_EQ(words[i], 0xDEADBEEF) << "at " << i;
}

TEST_F(PipelineTest, SpecializationDefaultAndReadbackThroughStaging) {
  const ComputePipeline fill(ctx(), {.spirv = FindShader("test_fill"),
                                     .storage_buffers = 1,
                                     .push_constant_bytes = 8,
                                     .name = "test_fill default"});  // kOffset = 0
  Buffer buffer(ctx(), {.size = 64 * 4, .name = "fill default"});
  DescriptorArena arena(ctx());
  DescriptorSet set = arena.Allocate(fill);
  set.Bind(0, buffer);
  ctx().Submit([&](VkCommandBuffer cmd) {
    Dispatch(cmd, fill, set, FillPush{64, 5}, 1, 1, 1);
    ComputeToTransferBarrier(cmd);
  });
  std::vector<uint32_t> words(64);
  DownloadFromBuffer(ctx(), buffer, std::as_writable_bytes(std::span(words)), 0,
                     TransferPath::Staging);
  for (uint32_t i = 0; i < 64; ++i) ASSERT_EQ(words[i], i * 5);
}

TEST_F(PipelineTest, BindingASubRangeWritesOnlyThere) {
  const ComputePipeline fill = Fill(1);
  const VkDeviceSize offset = AlignUp(256, ctx().limits().minStorageBufferOffsetAlignment);
  Buffer buffer(ctx(), {.size = offset + 128 * 4 + 256, .name = "sub-range"});
  const std::vector<uint32_t> zeros(buffer.size() / 4, 0);
  UploadToBuffer(ctx(), buffer, std::as_bytes(std::span(zeros)));
  DescriptorArena arena(ctx());
  DescriptorSet set = arena.Allocate(fill);
  set.Bind(0, buffer, offset, 128 * 4);
  ctx().Submit([&](VkCommandBuffer cmd) {
    Dispatch(cmd, fill, set, FillPush{128, 2}, 2, 1, 1);
    ComputeToHostBarrier(cmd);
  });
  const std::vector<uint32_t> words = Download(buffer);
  for (uint32_t i = 0; i < words.size(); ++i) {
    const uint32_t local = i - static_cast<uint32_t>(offset / 4);
    const bool inside = i >= offset / 4 && local < 128;
    ASSERT_EQ(words[i], inside ? local * 2 + 1 : 0u) << "at " << i;
  }
}

TEST_F(PipelineTest, ArenaGrowsAndResets) {
  const ComputePipeline fill = Fill(0);
  Buffer buffer(ctx(), {.size = 64 * 4, .name = "arena"});
  DescriptorArena arena(ctx(), /*sets_per_pool=*/4);
  std::vector<DescriptorSet> sets;
  for (int i = 0; i < 10; ++i) sets.push_back(arena.Allocate(fill));  // three pools
  for (auto& set : sets) set.Bind(0, buffer);
  ctx().Submit([&](VkCommandBuffer cmd) {
    for (uint32_t i = 0; i < sets.size(); ++i) {
      Dispatch(cmd, fill, sets[i], FillPush{64, i}, 1, 1, 1);
      ComputeToComputeBarrier(cmd);
    }
    ComputeToHostBarrier(cmd);
  });
  EXPECT_EQ(Download(buffer)[10], 10u * 9);  // the last dispatch wins
  arena.Reset();
  DescriptorSet again = arena.Allocate(fill);
  EXPECT_NE(again.handle(), VK_NULL_HANDLE);
}

TEST_F(PipelineTest, ArgumentChecks) {
  const ComputePipeline fill = Fill(0);
  Buffer storage(ctx(), {.size = 1024, .name = "storage"});
  Buffer staging(ctx(), {.size = 1024, .usage = VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                         .memory = MemoryUsage::Upload, .name = "not storage"});
  DescriptorArena arena(ctx());
  DescriptorSet set = arena.Allocate(fill);
  EXPECT_THROW(set.Bind(1, storage), std::invalid_argument);             // no binding 1
  EXPECT_THROW(set.Bind(0, staging), std::invalid_argument);             // no storage usage
  if (ctx().limits().minStorageBufferOffsetAlignment > 1) {
    EXPECT_THROW(set.Bind(0, storage, 1), std::invalid_argument);        // misaligned
  }
  EXPECT_THROW(set.Bind(0, storage, 1024), std::out_of_range);           // past the end
  EXPECT_THROW(set.Bind(0, storage, 0, 2048), std::out_of_range);        // range too long
  ctx().Submit([&](VkCommandBuffer cmd) {
    EXPECT_THROW(Dispatch(cmd, fill, set, FillPush{1, 1}, 1, 1, 1), std::invalid_argument)
        << "binding 0 was never bound";
    set.Bind(0, storage);
    const uint32_t four = 4;
    EXPECT_THROW(Dispatch(cmd, fill, set, &four, 4, 1, 1, 1), std::invalid_argument);
    EXPECT_THROW(Dispatch(cmd, fill, set, FillPush{1, 1}, ctx().limits().maxComputeWorkGroupCount[0] + 1u, 1, 1),
                 std::invalid_argument);
  });
  const std::vector<uint32_t> not_spirv = {1, 2, 3, 4, 5, 6};
  EXPECT_THROW(ComputePipeline(ctx(), {.spirv = not_spirv, .name = "junk"}), std::invalid_argument);
  EXPECT_THROW(ComputePipeline(ctx(), {.spirv = FindShader("test_fill"),
                                       .storage_buffers = 1,
                                       .push_constant_bytes = ctx().info().max_push_constants_size + 4,
                                       .name = "too many push bytes"}),
               std::invalid_argument);
}

TEST_F(PipelineTest, StorageRangeLimitIsEnforcedAtBind) {
  const ComputePipeline fill = Fill(0);
  const VkDeviceSize limit = ctx().info().max_storage_buffer_range;
  Buffer big(ctx(), {.size = limit + 4096, .name = "big"});
  DescriptorArena arena(ctx());
  DescriptorSet set = arena.Allocate(fill);
  try {
    set.Bind(0, big);
    FAIL() << "a binding past maxStorageBufferRange was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("more than this device's maxStorageBufferRange"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(set.Bind(0, big, 0, limit));  // one tile of it is fine
  EXPECT_NO_THROW(set.Bind(0, big, 4096));
}

TEST(FindShader, UnknownNameListsTheKnownOnes) {
  try {
    FindShader("no_such_kernel");
    FAIL() << "an unknown shader was found";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("\"no_such_kernel\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test_fill"), std::string::npos) << e.what();
  }
}

TEST(FindShader, OverrideDirectoryWins) {
  const auto embedded = FindShader("test_fill");
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vircam_shader_override_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    // The same code under a name nothing embeds proves the file was read.
    std::ofstream out(dir / "override_probe.spv", std::ios::binary);
    out.write(reinterpret_cast<const char*>(embedded.data()), embedded.size_bytes());
    std::ofstream junk(dir / "junk_probe.spv", std::ios::binary);
    junk << "not spirv!!!";
  }
  setenv("VIRCAM_SHADER_DIR", dir.c_str(), 1);
  const auto loaded = FindShader("override_probe");
  EXPECT_TRUE(std::equal(loaded.begin(), loaded.end(), embedded.begin(), embedded.end()));
  EXPECT_EQ(FindShader("override_probe").data(), loaded.data());  // cached
  EXPECT_EQ(FindShader("test_fill").data(), embedded.data());     // no file: embedded
  EXPECT_THROW(FindShader("junk_probe"), std::runtime_error);
  unsetenv("VIRCAM_SHADER_DIR");
  std::filesystem::remove_all(dir);
  EXPECT_THROW(FindShader("override_probe"), std::runtime_error);
}

}  // namespace
}  // namespace vircam::gpu
