#pragma once
// The GPU for users of the high-level API (Remapper and the other operations), without Vulkan
// headers: vircam creates its own device (Gpu(options)), or uses one that the host application
// already owns (Gpu::Adopt). `context()` is what the operations take:
//
//   vircam::Gpu gpu;                        // device choice as ContextOptions::device says
//   vircam::Remapper remapper(gpu.context());
//
// Code that needs Vulkan itself includes engine/gpu/context.h (gpu::Context) instead.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/gpu/device_features.h"

namespace vircam {

namespace gpu {
class Context;
}

struct GpuOptions {
  // "" -> env VIRCAM_DEVICE, else the first discrete GPU, integrated, virtual, then CPU device
  // (lavapipe); "1" -> that index; "llvmpipe" -> the first device whose name contains it.
  std::string device = {};
  // VK_LAYER_KHRONOS_validation on, its messages in validation_messages(). Throws if the layer
  // is not installed.
  bool validation = false;
};

// A host application's Vulkan objects, as the opaque pointers Vulkan's dispatchable handles are
// (VkInstance, VkPhysicalDevice, VkDevice and VkQueue are all `struct X_T*`): pass them as
// `reinterpret_cast<void*>(handle)`. The same rules as gpu::Context::Adopt: they must outlive the
// Gpu, which never destroys them; the instance is Vulkan 1.2 or later; `queue` belongs to
// `queue_family`, which supports compute; the host does not use `queue` while vircam submits.
// `enabled`: the optional features the host enabled when it created `device` (VkPhysicalDevice-
// Features / Vulkan11 / Vulkan12Features), which vircam's kernels may then use; default none.
struct HostVulkanDevice {
  void* instance = nullptr;
  void* physical_device = nullptr;
  void* device = nullptr;
  uint32_t queue_family = 0;
  void* queue = nullptr;
  gpu::DeviceFeatures enabled = {};
};

class Gpu {
 public:
  // Throws std::runtime_error (no usable device, an unknown --device choice listing the devices)
  // or gpu::VulkanError (a Vulkan call failed, named in the message).
  explicit Gpu(const GpuOptions& options = {});
  // Throws std::invalid_argument for null handles, a queue family without compute, or an
  // `enabled` feature the physical device does not have.
  static Gpu Adopt(const HostVulkanDevice& host);

  Gpu(Gpu&&) noexcept;
  Gpu& operator=(Gpu&&) noexcept;
  ~Gpu();

  gpu::Context& context() const { return *context_; }
  std::string device_name() const;  // "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string driver() const;       // "llvmpipe Mesa 22.3.6 (LLVM 15.0.6)"
  bool adopted() const;
  // The optional features enabled on the device: those vircam enabled, or the host's `enabled`.
  const gpu::DeviceFeatures& features() const;
  // Validation warnings and errors so far (GpuOptions::validation), "[error] VUID-...: ...".
  std::vector<std::string> validation_messages() const;

 private:
  explicit Gpu(std::unique_ptr<gpu::Context> context);
  std::unique_ptr<gpu::Context> context_;
};

}  // namespace vircam
