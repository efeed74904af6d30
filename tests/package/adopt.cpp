// A host application that owns its Vulkan device (created here with plain Vulkan, validation layer
// on, its own debug messenger) hands it to vircam::Gpu::Adopt, remaps on it, lets vircam go, then
// uses and destroys its device itself. Validation must report nothing, from start to end.
#include <vulkan/vulkan.h>

#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "engine/gpu/gpu.h"

namespace package_test {

int RemapOn(vircam::Gpu& gpu, const char* what);

namespace {

std::mutex g_mutex;
std::vector<std::string> g_messages;

VKAPI_ATTR VkBool32 VKAPI_CALL OnMessage(VkDebugUtilsMessageSeverityFlagBitsEXT, VkDebugUtilsMessageTypeFlagsEXT,
                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void*) {
  std::lock_guard lock(g_mutex);
  g_messages.push_back(data->pMessage);
  return VK_FALSE;
}

#define CHECK(call)                                                            \
  do {                                                                         \
    if (VkResult r_ = (call); r_ != VK_SUCCESS) {                              \
      std::printf("FAILED: %s returned %d\n", #call, int(r_));                 \
      return 1;                                                                \
    }                                                                          \
  } while (0)

}  // namespace

int AdoptedDevice() {
  VkDebugUtilsMessengerCreateInfoEXT messenger_info{};
  messenger_info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
  messenger_info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT;
  messenger_info.pfnUserCallback = OnMessage;
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "vircam package test host";
  app.apiVersion = VK_API_VERSION_1_2;
  const char* layer = "VK_LAYER_KHRONOS_validation";
  const char* extension = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
  VkInstanceCreateInfo instance_info{};
  instance_info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  instance_info.pNext = &messenger_info;  // also covers instance creation and destruction
  instance_info.pApplicationInfo = &app;
  instance_info.enabledLayerCount = 1;
  instance_info.ppEnabledLayerNames = &layer;
  instance_info.enabledExtensionCount = 1;
  instance_info.ppEnabledExtensionNames = &extension;
  VkInstance instance = VK_NULL_HANDLE;
  CHECK(vkCreateInstance(&instance_info, nullptr, &instance));
  auto create_messenger = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
      vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT"));
  auto destroy_messenger = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
      vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  CHECK(create_messenger(instance, &messenger_info, nullptr, &messenger));

  uint32_t count = 0;
  CHECK(vkEnumeratePhysicalDevices(instance, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  CHECK(vkEnumeratePhysicalDevices(instance, &count, devices.data()));
  if (devices.empty()) {
    std::printf("FAILED: no Vulkan device\n");
    return 1;
  }
  VkPhysicalDevice physical = devices[0];
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, families.data());
  uint32_t family = 0;
  while (family < count && !(families[family].queueFlags & VK_QUEUE_COMPUTE_BIT)) ++family;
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
  VkDevice device = VK_NULL_HANDLE;
  CHECK(vkCreateDevice(physical, &device_info, nullptr, &device));
  VkQueue queue = VK_NULL_HANDLE;
  vkGetDeviceQueue(device, family, 0, &queue);

  int failures = 0;
  try {
    vircam::Gpu gpu = vircam::Gpu::Adopt({instance, physical, device, family, queue});
    if (!gpu.adopted()) ++failures;
    failures += RemapOn(gpu, "remap on the host's adopted device");
  } catch (const std::exception& e) {
    std::printf("FAILED: %s\n", e.what());
    ++failures;
  }
  // vircam is gone: the host's device must still work, and be the host's to destroy.
  CHECK(vkQueueWaitIdle(queue));
  CHECK(vkDeviceWaitIdle(device));
  vkDestroyDevice(device, nullptr);
  destroy_messenger(instance, messenger, nullptr);
  vkDestroyInstance(instance, nullptr);
  for (const std::string& m : g_messages) std::printf("validation: %s\n", m.c_str());
  std::printf("adopted device: %zu validation messages\n", g_messages.size());
  return failures + int(!g_messages.empty());
}

}  // namespace package_test
