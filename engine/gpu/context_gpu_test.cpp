// Context on the real device (lavapipe in CI): listing, choosing a device, submission, and a
// validated create/destroy cycle that leaves nothing behind.
#include "engine/gpu/context.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/check.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/shaders.h"
#include "tests/support/gpu_fixture.h"

namespace vircam::gpu {
namespace {

using vircam::testing::GpuTest;

// Restores an environment variable when the test ends.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      setenv(name_, old_->c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

const DeviceInfo* FindLavapipe(const std::vector<DeviceInfo>& devices) {
  for (const auto& d : devices) {
    if (d.name.find("llvmpipe") != std::string::npos) return &d;
  }
  return nullptr;
}

TEST(ListDevices, FindsLavapipeWithItsLimits) {
  const auto devices = ListDevices();
  const DeviceInfo* lavapipe = FindLavapipe(devices);
  ASSERT_NE(lavapipe, nullptr) << "lavapipe (mesa-vulkan-drivers) is the CI device";
  EXPECT_EQ(lavapipe->type, VK_PHYSICAL_DEVICE_TYPE_CPU);
  EXPECT_EQ(lavapipe->type_name, "cpu");
  EXPECT_EQ(lavapipe->max_storage_buffer_range, uint64_t{128} << 20);
  EXPECT_GE(lavapipe->api_version, VK_API_VERSION_1_2);
  EXPECT_TRUE(lavapipe->has_compute_queue);
  EXPECT_NE(lavapipe->driver.find("llvmpipe"), std::string::npos) << lavapipe->driver;
  EXPECT_GE(lavapipe->max_memory_allocation_size, uint64_t{1} << 30);
  EXPECT_GE(lavapipe->max_compute_workgroup_invocations, 128u);  // Vulkan's minimum
  EXPECT_GE(lavapipe->max_compute_workgroup_count[0], 65535u);
  EXPECT_GE(lavapipe->max_push_constants_size, 128u);
  EXPECT_GE(lavapipe->max_image_dimension_2d, 4096u);
  EXPECT_GT(lavapipe->device_local_heap_bytes, 0u);
  for (uint32_t i = 0; i < devices.size(); ++i) EXPECT_EQ(devices[i].index, i);
}

class ContextTest : public GpuTest {};

TEST_F(ContextTest, SharedContextIsOnLavapipeWithItsLimits) {
  EXPECT_EQ(ctx().info().max_storage_buffer_range, uint64_t{128} << 20);
  EXPECT_EQ(ctx().limits().maxStorageBufferRange, 128u << 20);
  EXPECT_FALSE(ctx().adopted());
  EXPECT_NE(ctx().device(), VK_NULL_HANDLE);
  EXPECT_NE(ctx().queue(), VK_NULL_HANDLE);
}

TEST_F(ContextTest, ChoosesByNameIgnoringCaseAndByIndex) {
  const auto devices = ListDevices();
  const DeviceInfo* lavapipe = FindLavapipe(devices);
  ASSERT_NE(lavapipe, nullptr);
  {
    Context by_name({.device = "LLVMpipe", .validation = true});
    EXPECT_EQ(by_name.info().name, lavapipe->name);
    EXPECT_TRUE(by_name.validation_messages().empty());
  }
  {
    Context by_index({.device = std::to_string(lavapipe->index), .validation = true});
    EXPECT_EQ(by_index.info().index, lavapipe->index);
    EXPECT_EQ(by_index.info().name, lavapipe->name);
  }
}

TEST_F(ContextTest, EnvironmentVariableChoosesTheDevice) {
  {
    ScopedEnv env("VIRCAM_DEVICE", "llvmpipe");
    Context context;
    EXPECT_NE(context.info().name.find("llvmpipe"), std::string::npos);
  }
  ScopedEnv env("VIRCAM_DEVICE", "no-such-gpu");
  try {
    Context context;
    FAIL() << "VIRCAM_DEVICE=no-such-gpu was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("VIRCAM_DEVICE \"no-such-gpu\""), std::string::npos)
        << e.what();
  }
  // An explicit option wins over the environment.
  Context context({.device = "llvmpipe"});
  EXPECT_NE(context.info().name.find("llvmpipe"), std::string::npos);
}

TEST_F(ContextTest, UnknownDeviceListsTheAvailableOnes) {
  const auto devices = ListDevices();
  try {
    Context context({.device = "GeForce RTX 9999"});
    FAIL() << "an unknown device was accepted";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("\"GeForce RTX 9999\" matches no Vulkan device"), std::string::npos)
        << message;
    for (const auto& d : devices) {
      EXPECT_NE(message.find(std::to_string(d.index) + ": " + d.name), std::string::npos)
          << message;
    }
  }
  EXPECT_THROW(Context({.device = std::to_string(devices.size())}), std::runtime_error);
}

TEST_F(ContextTest, SubmitRunsAndWaits) {
  Buffer buffer(ctx(), {.size = 4096, .memory = MemoryUsage::Readback, .name = "fill target"});
  ctx().Submit([&](VkCommandBuffer cmd) {
    vkCmdFillBuffer(cmd, buffer.handle(), 0, VK_WHOLE_SIZE, 0xA5A5A5A5u);
    PipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  });
  buffer.invalidate();
  for (uint32_t word : buffer.map_as<uint32_t>()) ASSERT_EQ(word, 0xA5A5A5A5u);
}

TEST_F(ContextTest, ExceptionWhileRecordingSubmitsNothingAndLeavesTheContextUsable) {
  EXPECT_THROW(ctx().Submit([](VkCommandBuffer) { throw std::runtime_error("record failed"); }),
               std::runtime_error);
  int ran = 0;
  ctx().Submit([&](VkCommandBuffer) { ++ran; });
  EXPECT_EQ(ran, 1);
}

TEST_F(ContextTest, ConcurrentSubmitsAndAllocations) {
  // The validation layer's thread checks would report unsynchronized use of the pool or queue.
  std::vector<std::thread> threads;
  std::atomic<int> wrong{0};
  for (uint32_t t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (uint32_t i = 0; i < 10; ++i) {
        Buffer buffer(ctx(), {.size = 256, .memory = MemoryUsage::Readback, .name = "threaded"});
        const uint32_t value = t * 100 + i;
        ctx().Submit([&](VkCommandBuffer cmd) {
          vkCmdFillBuffer(cmd, buffer.handle(), 0, VK_WHOLE_SIZE, value);
          PipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                          VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
        });
        buffer.invalidate();
        for (uint32_t word : buffer.map_as<uint32_t>()) wrong += word != value;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(wrong, 0);
}

TEST_F(ContextTest, MovedContextKeepsWorking) {
  Context first({.device = "llvmpipe", .validation = true});
  const VkDevice device = first.device();
  Context second = std::move(first);
  EXPECT_EQ(second.device(), device);
  Buffer buffer(second, {.size = 256, .name = "after move"});  // the allocator moved along
  second.Submit([&](VkCommandBuffer cmd) { vkCmdFillBuffer(cmd, buffer.handle(), 0, 256, 1); });
  EXPECT_TRUE(second.validation_messages().empty());
}

// Creating and destroying a validated Context with a buffer, a pipeline and a submission must
// produce no message at all, including the leak reports the layer makes at vkDestroyDevice.
TEST(ContextLifetime, ValidatedCreateUseDestroyReportsNothing) {
  std::mutex mutex;
  std::vector<std::string> messages;
  {
    Context context({.device = "llvmpipe",
                     .validation = true,
                     .on_validation_message = [&](const std::string& m) {
                       std::lock_guard lock(mutex);
                       messages.push_back(m);
                     }});
    Buffer buffer(context, {.size = 1024, .name = "lifetime"});
    ComputePipeline pipeline(context, {.spirv = FindShader("test_fill"),
                                       .storage_buffers = 1,
                                       .push_constant_bytes = 8,
                                       .name = "test_fill"});
    DescriptorArena arena(context);
    DescriptorSet set = arena.Allocate(pipeline);
    set.Bind(0, buffer);
    const uint32_t push[2] = {256, 1};
    context.Submit([&](VkCommandBuffer cmd) { Dispatch(cmd, pipeline, set, push, 8, 4, 1, 1); });
  }
  std::string text;
  for (const auto& m : messages) text += "\n  " + m;
  EXPECT_TRUE(messages.empty()) << text;
}

// A messenger that sees a deliberate mistake proves that validation is really on; without this
// the empty-message checks everywhere else would pass with a dead layer too.
TEST(ContextLifetime, ValidationReallyReportsMistakes) {
  Context context({.device = "llvmpipe", .validation = true});
  VkBufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  info.size = 0;  // VUID-VkBufferCreateInfo-size-00912
  info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer buffer = VK_NULL_HANDLE;
  const VkResult result = vkCreateBuffer(context.device(), &info, nullptr, &buffer);
  if (result == VK_SUCCESS) vkDestroyBuffer(context.device(), buffer, nullptr);
  const auto messages = context.validation_messages();
  ASSERT_FALSE(messages.empty());
  EXPECT_NE(messages[0].find("[error]"), std::string::npos) << messages[0];
  EXPECT_NE(messages[0].find("VUID-VkBufferCreateInfo-size"), std::string::npos) << messages[0];
  context.clear_validation_messages();
  EXPECT_TRUE(context.validation_messages().empty());
}

}  // namespace
}  // namespace vircam::gpu
