#pragma once
// The Vulkan context: instance, the chosen physical device, a logical device with one compute
// queue, a command pool and the memory allocator. vircam creates it (Context(options)) or adopts a
// host application's device (Context::Adopt), in which case it destroys only what it created.
//
// Device choice (ContextOptions::device, else the environment variable VIRCAM_DEVICE):
//   ""            the first discrete GPU, else the first integrated, virtual, then CPU device
//                 (lavapipe), among devices with Vulkan 1.2 and a compute queue;
//   "1"           the device at that index in ListDevices() order;
//   "llvmpipe"    the first device whose name contains the text, ignoring case.
// An unknown choice is an error that lists the devices there are.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/gpu/device_features.h"

namespace vircam::gpu {

class Allocator;

// What a physical device is and the limits vircam must honour on it.
struct DeviceInfo {
  uint32_t index = 0;  // position in vkEnumeratePhysicalDevices order
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  std::string type_name;  // "discrete", "integrated", "virtual", "cpu", "other"
  uint32_t api_version = 0;
  std::string driver;  // driver name and version text, e.g. "llvmpipe Mesa 22.3.6 (LLVM 15.0.6)"
  uint64_t max_storage_buffer_range = 0;
  uint64_t max_texel_buffer_elements = 0;  // images are bound as R32_UINT texel buffers
  uint64_t max_memory_allocation_size = 0;
  uint32_t max_compute_workgroup_count[3] = {0, 0, 0};
  uint32_t max_compute_workgroup_invocations = 0;
  uint32_t max_push_constants_size = 0;
  uint32_t max_image_dimension_2d = 0;
  uint64_t device_local_heap_bytes = 0;  // the largest DEVICE_LOCAL heap
  bool has_compute_queue = false;
};

// "1.3.230"
std::string ApiVersionString(uint32_t api_version);

// Every physical device, through a temporary instance. Throws VulkanError if no Vulkan loader or
// driver can be used.
std::vector<DeviceInfo> ListDevices();

// The index into `devices` that `request` chooses (see the top of this file). `origin` names where
// the request came from for error messages ("--device", "VIRCAM_DEVICE"). Throws
// std::runtime_error listing `devices` when nothing matches or the match cannot run vircam.
uint32_t SelectDevice(std::span<const DeviceInfo> devices, std::string_view request,
                      std::string_view origin = "device");

struct ContextOptions {
  std::string device = {};  // "" -> env VIRCAM_DEVICE, else the default choice
  // Enables VK_LAYER_KHRONOS_validation and records its warnings and errors
  // (Context::validation_messages()). Throws if the layer is not installed.
  bool validation = false;
  // Also called with each recorded validation message, from whichever thread made the call;
  // it may be called while the Context is being destroyed, so it must not use the Context.
  std::function<void(const std::string&)> on_validation_message = {};
};

class Context {
 public:
  explicit Context(const ContextOptions& options = {});

  // Uses a host application's objects, which must outlive the Context and are never destroyed by
  // it; vircam creates only its command pool and memory. The instance must have been created for
  // Vulkan 1.2 or later, and `queue` must belong to `queue_family`, which must support compute.
  // `enabled` says which optional features the host enabled on `device` (std::invalid_argument
  // if one is a feature the physical device does not have). Vulkan requires the host not to use
  // `queue` while a Context::Submit is running.
  static Context Adopt(VkInstance instance, VkPhysicalDevice physical_device, VkDevice device,
                       uint32_t queue_family, VkQueue queue, const DeviceFeatures& enabled = {});

  Context(Context&&) noexcept;
  Context& operator=(Context&&) noexcept;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  ~Context();

  VkInstance instance() const noexcept;
  VkPhysicalDevice physical_device() const noexcept;
  VkDevice device() const noexcept;
  VkQueue queue() const noexcept;
  uint32_t queue_family() const noexcept;
  const DeviceInfo& info() const noexcept;
  const VkPhysicalDeviceLimits& limits() const noexcept;
  const DeviceFeatures& features() const noexcept;
  Allocator& allocator() const noexcept;
  bool adopted() const noexcept;

  // Validation warnings and errors recorded so far ("[error] VUID-...: ..."); empty when
  // validation is off or the context was adopted. Thread-safe.
  std::vector<std::string> validation_messages() const;
  void clear_validation_messages();

  // Records a one-time command buffer with `record`, submits it to the queue and waits for it to
  // finish. Thread-safe (submissions are serialized). Throws VulkanError on failure.
  void Submit(const std::function<void(VkCommandBuffer)>& record);
  // Submits an already recorded command buffer and waits for it. Thread-safe.
  void SubmitAndWait(VkCommandBuffer command_buffer);

  // Importing host memory as buffer memory (VK_EXT_external_memory_host, enabled where the device
  // has it): the pointer and size alignment it requires (minImportedHostPointerAlignment, 4 KiB
  // on lavapipe), or 0 where it cannot be used (no extension, or an adopted device).
  VkDeviceSize host_import_alignment() const noexcept;
  // The memory types host memory at `host` can be imported as (0 if none); 0 when
  // host_import_alignment() is 0.
  uint32_t HostPointerMemoryTypes(const void* host) const;

  // Names an object for validation messages and debuggers; does nothing without validation.
  void SetObjectName(VkObjectType type, uint64_t handle, std::string_view name) const;

 private:
  struct State;
  explicit Context(std::unique_ptr<State> state) noexcept;
  std::unique_ptr<State> state_;  // on the heap, so the allocator and the messenger's
                                  // user data keep their addresses when a Context is moved
};

}  // namespace vircam::gpu
