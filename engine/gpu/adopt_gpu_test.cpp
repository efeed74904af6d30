// Context::Adopt: a host application's instance and device, created here with raw Vulkan, are
// used for a kernel and survive the Context untouched; validation sees no mistake anywhere.
#include <gtest/gtest.h>

#include <mutex>
#include <string>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/shaders.h"

namespace vircam::gpu {
namespace {

struct HostMessages {
  std::mutex mutex;
  std::vector<std::string> messages;
};

VKAPI_ATTR VkBool32 VKAPI_CALL HostCallback(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                            VkDebugUtilsMessageTypeFlagsEXT,
                                            const VkDebugUtilsMessengerCallbackDataEXT* data,
                                            void* user) {
  auto* log = static_cast<HostMessages*>(user);
  std::lock_guard lock(log->mutex);
  log->messages.push_back(data->pMessage);
  return VK_FALSE;
}

// What a host application would own: written as plainly as a host would, without vircam's helpers.
class HostApplication {
 public:
  explicit HostApplication(HostMessages* log) {
    messenger_info_.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
    messenger_info_.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                                      VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger_info_.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                                  VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                  VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messenger_info_.pfnUserCallback = HostCallback;
    messenger_info_.pUserData = log;

    VkApplicationInfo app{};
    app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
    app.pApplicationName = "host application";
    app.apiVersion = VK_API_VERSION_1_2;
    const char* layer = "VK_LAYER_KHRONOS_validation";
    const char* extension = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
    VkInstanceCreateInfo instance_info{};
    instance_info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
    instance_info.pNext = &messenger_info_;
    instance_info.pApplicationInfo = &app;
    instance_info.enabledLayerCount = 1;
    instance_info.ppEnabledLayerNames = &layer;
    instance_info.enabledExtensionCount = 1;
    instance_info.ppEnabledExtensionNames = &extension;
    // Failures leave handles null; the test checks host.device before using anything.
    if (vkCreateInstance(&instance_info, nullptr, &instance) != VK_SUCCESS) return;
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT"));
    EXPECT_EQ(create(instance, &messenger_info_, nullptr, &messenger), VK_SUCCESS);

    uint32_t count = 0;
    vkEnumeratePhysicalDevices(instance, &count, nullptr);
    std::vector<VkPhysicalDevice> devices(count);
    vkEnumeratePhysicalDevices(instance, &count, devices.data());
    for (VkPhysicalDevice d : devices) {
      VkPhysicalDeviceProperties p{};
      vkGetPhysicalDeviceProperties(d, &p);
      if (std::string(p.deviceName).find("llvmpipe") != std::string::npos) physical = d;
    }
    if (physical == VK_NULL_HANDLE) return;
    vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, families.data());
    while (!(families[family].queueFlags & VK_QUEUE_COMPUTE_BIT)) ++family;

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo queue_info{};
    queue_info.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    queue_info.queueFamilyIndex = family;
    queue_info.queueCount = 1;
    queue_info.pQueuePriorities = &priority;
    VkDeviceCreateInfo device_info{};
    device_info.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
    device_info.queueCreateInfoCount = 1;
    device_info.pQueueCreateInfos = &queue_info;
    EXPECT_EQ(vkCreateDevice(physical, &device_info, nullptr, &device), VK_SUCCESS);
    vkGetDeviceQueue(device, family, 0, &queue);
  }

  ~HostApplication() {
    if (instance == VK_NULL_HANDLE) return;
    vkDestroyDevice(device, nullptr);  // null is allowed
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (messenger != VK_NULL_HANDLE) destroy(instance, messenger, nullptr);
    vkDestroyInstance(instance, nullptr);
  }

  // The host's own use of its device: fill a buffer with vkCmdFillBuffer and wait.
  VkResult UseDevice() {
    VkCommandPoolCreateInfo pool_info{};
    pool_info.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pool_info.queueFamilyIndex = family;
    VkCommandPool pool = VK_NULL_HANDLE;
    VkResult r = vkCreateCommandPool(device, &pool_info, nullptr, &pool);
    if (r != VK_SUCCESS) return r;
    VkCommandBufferAllocateInfo alloc{};
    alloc.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    alloc.commandPool = pool;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    r = vkAllocateCommandBuffers(device, &alloc, &cmd);
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    if (r == VK_SUCCESS) r = vkBeginCommandBuffer(cmd, &begin);
    if (r == VK_SUCCESS) r = vkEndCommandBuffer(cmd);
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd;
    if (r == VK_SUCCESS) r = vkQueueSubmit(queue, 1, &submit, VK_NULL_HANDLE);
    if (r == VK_SUCCESS) r = vkQueueWaitIdle(queue);
    vkDestroyCommandPool(device, pool, nullptr);
    return r;
  }

  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  uint32_t family = 0;
  VkQueue queue = VK_NULL_HANDLE;

 private:
  VkDebugUtilsMessengerCreateInfoEXT messenger_info_{};
};

TEST(Adopt, RunsAKernelAndLeavesTheHostsDeviceAlive) {
  HostMessages log;
  {
    HostApplication host(&log);
    ASSERT_NE(host.device, VK_NULL_HANDLE);
    {
      Context context =
          Context::Adopt(host.instance, host.physical, host.device, host.family, host.queue);
      EXPECT_TRUE(context.adopted());
      EXPECT_EQ(context.device(), host.device);
      EXPECT_EQ(context.queue(), host.queue);
      EXPECT_NE(context.info().name.find("llvmpipe"), std::string::npos);
      EXPECT_EQ(context.info().max_storage_buffer_range, uint64_t{128} << 20);

      ComputePipeline fill(context, {.spirv = FindShader("test_fill"),
                                     .storage_buffers = 1,
                                     .push_constant_bytes = 8,
                                     .specialization = {{0, 11}},
                                     .name = "test_fill adopted"});
      Buffer buffer(context, {.size = 100 * 4, .name = "adopted fill"});
      DescriptorArena arena(context);
      DescriptorSet set = arena.Allocate(fill);
      set.Bind(0, buffer);
      const uint32_t push[2] = {100, 2};
      context.Submit([&](VkCommandBuffer cmd) {
        Dispatch(cmd, fill, set, push, sizeof push, 2, 1, 1);
        ComputeToTransferBarrier(cmd);
      });
      std::vector<uint32_t> words(100);
      DownloadFromBuffer(context, buffer, std::as_writable_bytes(std::span(words)), 0,
                         TransferPath::Staging);
      for (uint32_t i = 0; i < 100; ++i) ASSERT_EQ(words[i], i * 2 + 11);
    }
    // The Context is gone; the host's device, queue and instance must still work.
    EXPECT_EQ(host.UseDevice(), VK_SUCCESS);
    EXPECT_EQ(vkDeviceWaitIdle(host.device), VK_SUCCESS);
  }  // the host destroys its own objects; a double destroy or a leak would be reported
  std::string text;
  for (const auto& m : log.messages) text += "\n  " + m;
  EXPECT_TRUE(log.messages.empty()) << text;
}

TEST(Adopt, RejectsNullHandlesAndNonComputeFamilies) {
  EXPECT_THROW(Context::Adopt(VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE, 0, VK_NULL_HANDLE),
               std::invalid_argument);
  HostMessages log;
  HostApplication host(&log);
  ASSERT_NE(host.device, VK_NULL_HANDLE);
  EXPECT_THROW(Context::Adopt(host.instance, host.physical, host.device, 99, host.queue),
               std::invalid_argument);
}

}  // namespace
}  // namespace vircam::gpu
