#include "engine/gpu/context.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>

#include "engine/gpu/check.h"
#include "engine/gpu/command.h"
#include "engine/gpu/memory.h"

namespace vircam::gpu {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
constexpr uint32_t kApiVersion = VK_API_VERSION_1_2;

// Recorded validation messages. The debug messenger points at it, so it must outlive the instance.
class ValidationLog {
 public:
  std::function<void(const std::string&)> on_message;

  void Add(std::string message) {
    if (on_message) on_message(message);
    std::lock_guard lock(mutex_);
    messages_.push_back(std::move(message));
  }
  std::vector<std::string> Get() const {
    std::lock_guard lock(mutex_);
    return messages_;
  }
  void Clear() {
    std::lock_guard lock(mutex_);
    messages_.clear();
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> messages_;
};

VKAPI_ATTR VkBool32 VKAPI_CALL OnDebugMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                              const VkDebugUtilsMessengerCallbackDataEXT* data,
                                              void* user) {
  // Vulkan calls this from inside the call that failed validation: nothing may escape.
  try {
    std::string text = severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "[error] "
                                                                                  : "[warning] ";
    text += data->pMessage != nullptr ? data->pMessage : "(no message)";
    static_cast<ValidationLog*>(user)->Add(std::move(text));
  } catch (...) {
  }
  return VK_FALSE;  // never abort the call that triggered the message
}

VkDebugUtilsMessengerCreateInfoEXT MessengerInfo(ValidationLog* log) {
  VkDebugUtilsMessengerCreateInfoEXT info{};
  info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
  info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                         VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  info.pfnUserCallback = OnDebugMessage;
  info.pUserData = log;
  return info;
}

// Owners of the objects only a vircam-created context destroys. They live inside Context::State,
// which never moves, so they need no move operations.
struct InstanceOwner {
  VkInstance handle = VK_NULL_HANDLE;
  InstanceOwner() = default;
  InstanceOwner(const InstanceOwner&) = delete;
  InstanceOwner& operator=(const InstanceOwner&) = delete;
  ~InstanceOwner() {
    if (handle != VK_NULL_HANDLE) vkDestroyInstance(handle, nullptr);
  }
};

struct MessengerOwner {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT handle = VK_NULL_HANDLE;
  PFN_vkDestroyDebugUtilsMessengerEXT destroy = nullptr;
  MessengerOwner() = default;
  MessengerOwner(const MessengerOwner&) = delete;
  MessengerOwner& operator=(const MessengerOwner&) = delete;
  ~MessengerOwner() {
    if (handle != VK_NULL_HANDLE) destroy(instance, handle, nullptr);
  }
};

struct DeviceOwner {
  VkDevice handle = VK_NULL_HANDLE;
  DeviceOwner() = default;
  DeviceOwner(const DeviceOwner&) = delete;
  DeviceOwner& operator=(const DeviceOwner&) = delete;
  ~DeviceOwner() {
    if (handle != VK_NULL_HANDLE) vkDestroyDevice(handle, nullptr);
  }
};

template <class T, class F>
std::vector<T> Enumerate(const char* call, F&& f) {
  uint32_t count = 0;
  Check(f(&count, nullptr), call);
  std::vector<T> items(count);
  Check(f(&count, items.data()), call);  // VK_INCOMPLETE (the list grew in between) throws
  items.resize(count);
  return items;
}

bool HasExtension(const std::vector<VkExtensionProperties>& extensions, const char* name) {
  return std::any_of(extensions.begin(), extensions.end(),
                     [&](const auto& e) { return std::strcmp(e.extensionName, name) == 0; });
}

// Creates an instance for Vulkan 1.2; with `log`, enables validation and chains a messenger so
// messages from vkCreateInstance / vkDestroyInstance are recorded too.
VkInstance CreateInstance(ValidationLog* log) {
  uint32_t loader_version = VK_API_VERSION_1_0;
  Check(vkEnumerateInstanceVersion(&loader_version), "vkEnumerateInstanceVersion");
  if (loader_version < VK_API_VERSION_1_1) {
    throw std::runtime_error("the Vulkan loader supports only Vulkan " +
                             ApiVersionString(loader_version) + "; vircam needs 1.2");
  }
  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  const auto available = Enumerate<VkExtensionProperties>(
      "vkEnumerateInstanceExtensionProperties", [](uint32_t* n, VkExtensionProperties* p) {
        return vkEnumerateInstanceExtensionProperties(nullptr, n, p);
      });
  VkInstanceCreateFlags flags = 0;
  // Lists devices that are not fully conformant (MoltenVK); they then need the portability
  // subset extension on the device, which CreateContextDevice enables.
  if (HasExtension(available, VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME)) {
    extensions.push_back(VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME);
    flags |= VK_INSTANCE_CREATE_ENUMERATE_PORTABILITY_BIT_KHR;
  }
  VkDebugUtilsMessengerCreateInfoEXT messenger{};
  if (log != nullptr) {
    const auto installed = Enumerate<VkLayerProperties>(
        "vkEnumerateInstanceLayerProperties",
        [](uint32_t* n, VkLayerProperties* p) { return vkEnumerateInstanceLayerProperties(n, p); });
    const bool found = std::any_of(installed.begin(), installed.end(), [](const auto& l) {
      return std::strcmp(l.layerName, kValidationLayer) == 0;
    });
    if (!found) {
      throw std::runtime_error(
          std::string("validation was asked for, but the Vulkan layer ") + kValidationLayer +
          " is not installed (Debian/Ubuntu: apt install vulkan-validationlayers, or point "
          "VK_LAYER_PATH at the Vulkan SDK's layers)");
    }
    const auto layer_extensions = Enumerate<VkExtensionProperties>(
        "vkEnumerateInstanceExtensionProperties", [](uint32_t* n, VkExtensionProperties* p) {
          return vkEnumerateInstanceExtensionProperties(kValidationLayer, n, p);
        });
    if (!HasExtension(available, VK_EXT_DEBUG_UTILS_EXTENSION_NAME) &&
        !HasExtension(layer_extensions, VK_EXT_DEBUG_UTILS_EXTENSION_NAME)) {
      throw std::runtime_error("validation was asked for, but the Vulkan instance has no " +
                               std::string(VK_EXT_DEBUG_UTILS_EXTENSION_NAME) + " extension");
    }
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    messenger = MessengerInfo(log);
  }
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "vircam";
  app.pEngineName = "vircam";
  app.apiVersion = kApiVersion;
  VkInstanceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  info.pNext = log != nullptr ? &messenger : nullptr;
  info.flags = flags;
  info.pApplicationInfo = &app;
  info.enabledLayerCount = static_cast<uint32_t>(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  VkInstance instance = VK_NULL_HANDLE;
  const VkResult result = vkCreateInstance(&info, nullptr, &instance);
  if (result == VK_ERROR_INCOMPATIBLE_DRIVER) {
    throw VulkanError(result, "vkCreateInstance failed: VK_ERROR_INCOMPATIBLE_DRIVER (no Vulkan "
                              "driver is installed; for the CPU driver lavapipe: apt install "
                              "mesa-vulkan-drivers)");
  }
  Check(result, "vkCreateInstance");
  return instance;
}

std::vector<VkPhysicalDevice> PhysicalDevices(VkInstance instance) {
  return Enumerate<VkPhysicalDevice>("vkEnumeratePhysicalDevices",
                                     [&](uint32_t* n, VkPhysicalDevice* p) {
                                       return vkEnumeratePhysicalDevices(instance, n, p);
                                     });
}

std::vector<VkQueueFamilyProperties> QueueFamilies(VkPhysicalDevice device) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
  families.resize(count);
  return families;
}

std::optional<uint32_t> ComputeQueueFamily(VkPhysicalDevice device) {
  const auto families = QueueFamilies(device);
  for (uint32_t i = 0; i < families.size(); ++i) {
    if ((families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && families[i].queueCount > 0) return i;
  }
  return std::nullopt;
}

std::string TypeName(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return "cpu";
    default:
      return "other";
  }
}

DeviceInfo QueryDeviceInfo(VkPhysicalDevice device, uint32_t index) {
  VkPhysicalDeviceProperties basic{};
  vkGetPhysicalDeviceProperties(device, &basic);
  // Extension structs may only be chained for the device's own API version.
  VkPhysicalDeviceProperties2 properties{};
  properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  VkPhysicalDeviceMaintenance3Properties maintenance3{};
  maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceDriverProperties driver{};
  driver.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
  if (basic.apiVersion >= VK_API_VERSION_1_1) properties.pNext = &maintenance3;
  if (basic.apiVersion >= VK_API_VERSION_1_2) maintenance3.pNext = &driver;
  vkGetPhysicalDeviceProperties2(device, &properties);
  const VkPhysicalDeviceLimits& limits = properties.properties.limits;

  DeviceInfo info;
  info.index = index;
  info.name = basic.deviceName;
  info.type = basic.deviceType;
  info.type_name = TypeName(basic.deviceType);
  info.api_version = basic.apiVersion;
  if (basic.apiVersion >= VK_API_VERSION_1_2) {
    info.driver = driver.driverName;
    if (driver.driverInfo[0] != '\0') info.driver += std::string(" ") + driver.driverInfo;
  } else {
    info.driver = "driver version " + std::to_string(basic.driverVersion);
  }
  info.max_storage_buffer_range = limits.maxStorageBufferRange;
  info.max_texel_buffer_elements = limits.maxTexelBufferElements;
  info.max_memory_allocation_size = maintenance3.maxMemoryAllocationSize;
  for (int i = 0; i < 3; ++i) info.max_compute_workgroup_count[i] = limits.maxComputeWorkGroupCount[i];
  info.max_compute_workgroup_invocations = limits.maxComputeWorkGroupInvocations;
  info.max_push_constants_size = limits.maxPushConstantsSize;
  info.max_image_dimension_2d = limits.maxImageDimension2D;
  VkPhysicalDeviceMemoryProperties memory{};
  vkGetPhysicalDeviceMemoryProperties(device, &memory);
  for (uint32_t i = 0; i < memory.memoryHeapCount; ++i) {
    if (memory.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) {
      info.device_local_heap_bytes = std::max(info.device_local_heap_bytes, memory.memoryHeaps[i].size);
    }
  }
  if (basic.apiVersion < VK_API_VERSION_1_1) info.max_memory_allocation_size = info.device_local_heap_bytes;
  info.has_compute_queue = ComputeQueueFamily(device).has_value();
  return info;
}

std::string Describe(const DeviceInfo& d) {
  return std::to_string(d.index) + ": " + d.name + " (" + d.type_name + ", Vulkan " +
         ApiVersionString(d.api_version) + ")";
}

std::string DeviceList(std::span<const DeviceInfo> devices) {
  if (devices.empty()) return "  (no Vulkan devices)";
  std::string out;
  for (const auto& d : devices) out += (out.empty() ? "  " : "\n  ") + Describe(d);
  return out;
}

// Why `d` cannot run vircam, or "" if it can.
std::string Unusable(const DeviceInfo& d) {
  if (d.api_version < kApiVersion) {
    return "it supports Vulkan " + ApiVersionString(d.api_version) + "; vircam needs 1.2";
  }
  if (!d.has_compute_queue) return "it has no compute queue";
  return "";
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

std::string ApiVersionString(uint32_t v) {
  return std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v)) +
         "." + std::to_string(VK_API_VERSION_PATCH(v));
}

std::vector<DeviceInfo> ListDevices() {
  InstanceOwner instance;
  instance.handle = CreateInstance(nullptr);
  const auto physical = PhysicalDevices(instance.handle);
  std::vector<DeviceInfo> devices;
  for (uint32_t i = 0; i < physical.size(); ++i) devices.push_back(QueryDeviceInfo(physical[i], i));
  return devices;
}

uint32_t SelectDevice(std::span<const DeviceInfo> devices, std::string_view request,
                      std::string_view origin) {
  if (request.empty()) {
    for (VkPhysicalDeviceType type :
         {VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU,
          VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU, VK_PHYSICAL_DEVICE_TYPE_CPU,
          VK_PHYSICAL_DEVICE_TYPE_OTHER}) {
      for (uint32_t i = 0; i < devices.size(); ++i) {
        if (devices[i].type == type && Unusable(devices[i]).empty()) return i;
      }
    }
    throw std::runtime_error(
        devices.empty() ? "no Vulkan devices found (is a Vulkan driver installed? For the CPU "
                          "driver lavapipe: apt install mesa-vulkan-drivers)"
                        : "no Vulkan device can run vircam (it needs Vulkan 1.2 and a compute "
                          "queue); devices:\n" + DeviceList(devices));
  }
  const std::string quoted = std::string(origin) + " \"" + std::string(request) + "\"";
  std::optional<uint32_t> chosen;
  if (std::all_of(request.begin(), request.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    uint32_t index = 0;
    const auto [end, error] = std::from_chars(request.data(), request.data() + request.size(), index);
    if (error == std::errc() && end == request.data() + request.size() && index < devices.size()) {
      chosen = index;
    } else {
      throw std::runtime_error(quoted + ": there is no Vulkan device with that index; devices:\n" +
                               DeviceList(devices));
    }
  } else {
    const std::string needle = Lower(request);
    for (uint32_t i = 0; i < devices.size() && !chosen; ++i) {
      if (Lower(devices[i].name).find(needle) != std::string::npos) chosen = i;
    }
    if (!chosen) {
      throw std::runtime_error(quoted + " matches no Vulkan device; devices:\n" +
                               DeviceList(devices));
    }
  }
  if (const std::string why = Unusable(devices[*chosen]); !why.empty()) {
    throw std::runtime_error(quoted + " chose device " + Describe(devices[*chosen]) +
                             ", which cannot run vircam: " + why);
  }
  return *chosen;
}

struct Context::State {
  ValidationLog log;  // first member, destroyed last: the messenger points at it
  InstanceOwner owned_instance;
  MessengerOwner messenger;
  DeviceOwner owned_device;

  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
  bool adopted = false;
  DeviceInfo info;
  VkPhysicalDeviceLimits limits{};
  DeviceFeatures features;
  PFN_vkSetDebugUtilsObjectNameEXT set_object_name = nullptr;
  VkDeviceSize host_import_alignment = 0;  // 0: VK_EXT_external_memory_host not enabled
  PFN_vkGetMemoryHostPointerPropertiesEXT host_pointer_properties = nullptr;

  std::mutex submit_mutex;  // the pool and the queue are externally synchronized objects
  CommandPool command_pool;
  std::unique_ptr<Allocator> allocator;

  State() = default;
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  ~State() {
    // Nothing of ours should be pending (Submit waits), but a wait before destroying the
    // device makes that certain. Its result cannot be acted on in a destructor.
    if (owned_device.handle != VK_NULL_HANDLE) (void)vkDeviceWaitIdle(owned_device.handle);
  }

  // What both the creating and the adopting constructor do once the device exists.
  void Finish() {
    VkPhysicalDeviceProperties properties{};
    vkGetPhysicalDeviceProperties(physical_device, &properties);
    limits = properties.limits;
    command_pool = CommandPool(device, queue_family);
    allocator = std::make_unique<Allocator>(physical_device, device);
  }
};

Context::Context(std::unique_ptr<State> state) noexcept : state_(std::move(state)) {}

Context::Context(const ContextOptions& options) {
  auto s = std::make_unique<State>();
  s->log.on_message = options.on_validation_message;
  std::string request = options.device;
  std::string_view origin = "device";
  if (request.empty()) {
    if (const char* env = std::getenv("VIRCAM_DEVICE"); env != nullptr && *env != '\0') {
      request = env;
      origin = "VIRCAM_DEVICE";
    }
  }

  s->instance = s->owned_instance.handle = CreateInstance(options.validation ? &s->log : nullptr);
  if (options.validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(s->instance, "vkCreateDebugUtilsMessengerEXT"));
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(s->instance, "vkDestroyDebugUtilsMessengerEXT"));
    s->set_object_name = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
        vkGetInstanceProcAddr(s->instance, "vkSetDebugUtilsObjectNameEXT"));
    if (create == nullptr || destroy == nullptr) {
      throw std::runtime_error("VK_EXT_debug_utils is enabled but its functions are missing");
    }
    const VkDebugUtilsMessengerCreateInfoEXT info = MessengerInfo(&s->log);
    Check(create(s->instance, &info, nullptr, &s->messenger.handle),
          "vkCreateDebugUtilsMessengerEXT");
    s->messenger.instance = s->instance;
    s->messenger.destroy = destroy;
  }

  const auto physical = PhysicalDevices(s->instance);
  std::vector<DeviceInfo> devices;
  for (uint32_t i = 0; i < physical.size(); ++i) devices.push_back(QueryDeviceInfo(physical[i], i));
  const uint32_t index = SelectDevice(devices, request, origin);
  s->physical_device = physical[index];
  s->info = devices[index];
  s->queue_family = *ComputeQueueFamily(s->physical_device);  // SelectDevice checked there is one

  // Enable the optional features kernels may use, where the device has them.
  VkPhysicalDeviceVulkan12Features has12{};
  has12.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
  VkPhysicalDeviceVulkan11Features has11{};
  has11.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES;
  VkPhysicalDeviceFeatures2 has{};
  has.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
  has.pNext = &has11;
  has11.pNext = &has12;
  vkGetPhysicalDeviceFeatures2(s->physical_device, &has);
  VkPhysicalDeviceVulkan12Features use12{};
  use12.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
  VkPhysicalDeviceVulkan11Features use11{};
  use11.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES;
  VkPhysicalDeviceFeatures2 use{};
  use.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
  use.pNext = &use11;
  use11.pNext = &use12;
  use.features.shaderInt16 = has.features.shaderInt16;
  use.features.shaderInt64 = has.features.shaderInt64;
  use.features.shaderFloat64 = has.features.shaderFloat64;
  use11.storageBuffer16BitAccess = has11.storageBuffer16BitAccess;
  use12.shaderInt8 = has12.shaderInt8;
  use12.shaderFloat16 = has12.shaderFloat16;
  use12.storageBuffer8BitAccess = has12.storageBuffer8BitAccess;
  use12.scalarBlockLayout = has12.scalarBlockLayout;
  use12.timelineSemaphore = has12.timelineSemaphore;
  DeviceFeatures& f = s->features;
  f.shader_int16 = use.features.shaderInt16;
  f.shader_int64 = use.features.shaderInt64;
  f.shader_float64 = use.features.shaderFloat64;
  f.storage_buffer_16bit = use11.storageBuffer16BitAccess;
  f.shader_int8 = use12.shaderInt8;
  f.shader_float16 = use12.shaderFloat16;
  f.storage_buffer_8bit = use12.storageBuffer8BitAccess;
  f.scalar_block_layout = use12.scalarBlockLayout;
  f.timeline_semaphore = use12.timelineSemaphore;

  std::vector<const char*> extensions;
  const auto available = Enumerate<VkExtensionProperties>(
      "vkEnumerateDeviceExtensionProperties", [&](uint32_t* n, VkExtensionProperties* p) {
        return vkEnumerateDeviceExtensionProperties(s->physical_device, nullptr, n, p);
      });
  // Required wherever a non-conformant (portability) device advertises it.
  if (HasExtension(available, "VK_KHR_portability_subset")) {
    extensions.push_back("VK_KHR_portability_subset");
  }
  // Zero-copy outputs: the caller's memory imported as a buffer (Buffer::ImportHost).
  const bool host_import = HasExtension(available, VK_EXT_EXTERNAL_MEMORY_HOST_EXTENSION_NAME);
  if (host_import) extensions.push_back(VK_EXT_EXTERNAL_MEMORY_HOST_EXTENSION_NAME);

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue_info{};
  queue_info.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  queue_info.queueFamilyIndex = s->queue_family;
  queue_info.queueCount = 1;
  queue_info.pQueuePriorities = &priority;
  VkDeviceCreateInfo device_info{};
  device_info.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  device_info.pNext = &use;
  device_info.queueCreateInfoCount = 1;
  device_info.pQueueCreateInfos = &queue_info;
  device_info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  device_info.ppEnabledExtensionNames = extensions.data();
  Check(vkCreateDevice(s->physical_device, &device_info, nullptr, &s->owned_device.handle),
        "vkCreateDevice");
  s->device = s->owned_device.handle;
  vkGetDeviceQueue(s->device, s->queue_family, 0, &s->queue);
  if (host_import) {
    s->host_pointer_properties = reinterpret_cast<PFN_vkGetMemoryHostPointerPropertiesEXT>(
        vkGetDeviceProcAddr(s->device, "vkGetMemoryHostPointerPropertiesEXT"));
    VkPhysicalDeviceExternalMemoryHostPropertiesEXT host{};
    host.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_EXTERNAL_MEMORY_HOST_PROPERTIES_EXT;
    VkPhysicalDeviceProperties2 properties{};
    properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    properties.pNext = &host;
    vkGetPhysicalDeviceProperties2(s->physical_device, &properties);
    // A power of two by the spec; anything else is treated as no support.
    const VkDeviceSize a = host.minImportedHostPointerAlignment;
    if (s->host_pointer_properties != nullptr && a != 0 && (a & (a - 1)) == 0) s->host_import_alignment = a;
  }
  s->Finish();
  state_ = std::move(s);
}

VkDeviceSize Context::host_import_alignment() const noexcept { return state_->host_import_alignment; }

uint32_t Context::HostPointerMemoryTypes(const void* host) const {
  if (state_->host_import_alignment == 0) return 0;
  VkMemoryHostPointerPropertiesEXT properties{};
  properties.sType = VK_STRUCTURE_TYPE_MEMORY_HOST_POINTER_PROPERTIES_EXT;
  if (state_->host_pointer_properties(state_->device, VK_EXTERNAL_MEMORY_HANDLE_TYPE_HOST_ALLOCATION_BIT_EXT, host,
                                      &properties) != VK_SUCCESS)
    return 0;
  return properties.memoryTypeBits;
}

Context Context::Adopt(VkInstance instance, VkPhysicalDevice physical_device, VkDevice device,
                       uint32_t queue_family, VkQueue queue, const DeviceFeatures& enabled) {
  if (instance == VK_NULL_HANDLE || physical_device == VK_NULL_HANDLE ||
      device == VK_NULL_HANDLE || queue == VK_NULL_HANDLE) {
    throw std::invalid_argument("Context::Adopt needs an instance, physical device, device and "
                                "queue (one is VK_NULL_HANDLE)");
  }
  auto s = std::make_unique<State>();
  s->adopted = true;
  s->instance = instance;
  s->physical_device = physical_device;
  s->device = device;
  s->queue = queue;
  s->queue_family = queue_family;
  s->features = enabled;
  const auto physical = PhysicalDevices(instance);
  const auto it = std::find(physical.begin(), physical.end(), physical_device);
  if (it == physical.end()) {
    throw std::invalid_argument("Context::Adopt: the physical device does not belong to the instance");
  }
  s->info = QueryDeviceInfo(physical_device, static_cast<uint32_t>(it - physical.begin()));
  if (s->info.api_version < kApiVersion) {
    throw std::invalid_argument("Context::Adopt: " + Describe(s->info) +
                                " supports only Vulkan " + ApiVersionString(s->info.api_version) +
                                "; vircam needs 1.2");
  }
  const auto families = QueueFamilies(physical_device);
  if (queue_family >= families.size() || !(families[queue_family].queueFlags & VK_QUEUE_COMPUTE_BIT)) {
    throw std::invalid_argument("Context::Adopt: queue family " + std::to_string(queue_family) +
                                " of " + s->info.name + " does not support compute");
  }
  // A feature claimed but not on the device would make a kernel that relies on it undefined.
  VkPhysicalDeviceVulkan12Features has12{};
  has12.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
  VkPhysicalDeviceVulkan11Features has11{};
  has11.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES;
  has11.pNext = &has12;
  VkPhysicalDeviceFeatures2 has{};
  has.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
  has.pNext = &has11;
  vkGetPhysicalDeviceFeatures2(physical_device, &has);
  const std::pair<bool, VkBool32> claims[] = {
      {enabled.shader_int16, has.features.shaderInt16},        {enabled.shader_int64, has.features.shaderInt64},
      {enabled.shader_float64, has.features.shaderFloat64},    {enabled.shader_int8, has12.shaderInt8},
      {enabled.shader_float16, has12.shaderFloat16},           {enabled.storage_buffer_8bit, has12.storageBuffer8BitAccess},
      {enabled.storage_buffer_16bit, has11.storageBuffer16BitAccess},
      {enabled.scalar_block_layout, has12.scalarBlockLayout},  {enabled.timeline_semaphore, has12.timelineSemaphore}};
  constexpr const char* kNames[] = {"shader_int16", "shader_int64", "shader_float64", "shader_int8", "shader_float16",
                                    "storage_buffer_8bit", "storage_buffer_16bit", "scalar_block_layout",
                                    "timeline_semaphore"};
  for (size_t i = 0; i < std::size(claims); ++i)
    if (claims[i].first && !claims[i].second)
      throw std::invalid_argument("Context::Adopt: feature " + std::string(kNames[i]) + " is enabled but " +
                                  s->info.name + " does not have it");
  s->Finish();
  return Context(std::move(s));
}

Context::Context(Context&&) noexcept = default;
Context& Context::operator=(Context&&) noexcept = default;
Context::~Context() = default;

VkInstance Context::instance() const noexcept { return state_->instance; }
VkPhysicalDevice Context::physical_device() const noexcept { return state_->physical_device; }
VkDevice Context::device() const noexcept { return state_->device; }
VkQueue Context::queue() const noexcept { return state_->queue; }
uint32_t Context::queue_family() const noexcept { return state_->queue_family; }
const DeviceInfo& Context::info() const noexcept { return state_->info; }
const VkPhysicalDeviceLimits& Context::limits() const noexcept { return state_->limits; }
const DeviceFeatures& Context::features() const noexcept { return state_->features; }
Allocator& Context::allocator() const noexcept { return *state_->allocator; }
bool Context::adopted() const noexcept { return state_->adopted; }

std::vector<std::string> Context::validation_messages() const { return state_->log.Get(); }
void Context::clear_validation_messages() { state_->log.Clear(); }

void Context::Submit(const std::function<void(VkCommandBuffer)>& record) {
  std::lock_guard lock(state_->submit_mutex);
  RecordSubmitAndWait(state_->command_pool, state_->queue, record);
}

void Context::SubmitAndWait(VkCommandBuffer command_buffer) {
  std::lock_guard lock(state_->submit_mutex);
  gpu::SubmitAndWait(state_->device, state_->queue, command_buffer);
}

void Context::SetObjectName(VkObjectType type, uint64_t handle, std::string_view name) const {
  if (state_->set_object_name == nullptr || name.empty()) return;
  const std::string text(name);
  VkDebugUtilsObjectNameInfoEXT info{};
  info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT;
  info.objectType = type;
  info.objectHandle = handle;
  info.pObjectName = text.c_str();
  Check(state_->set_object_name(state_->device, &info), "vkSetDebugUtilsObjectNameEXT");
}

}  // namespace vircam::gpu
