#include "engine/gpu/gpu.h"

#include "engine/gpu/context.h"

namespace vircam {

Gpu::Gpu(const GpuOptions& options)
    : context_(std::make_unique<gpu::Context>(
          gpu::ContextOptions{.device = options.device, .validation = options.validation})) {}

Gpu::Gpu(std::unique_ptr<gpu::Context> context) : context_(std::move(context)) {}

Gpu Gpu::Adopt(const HostVulkanDevice& host) {
  return Gpu(std::make_unique<gpu::Context>(gpu::Context::Adopt(
      static_cast<VkInstance>(host.instance), static_cast<VkPhysicalDevice>(host.physical_device),
      static_cast<VkDevice>(host.device), host.queue_family, static_cast<VkQueue>(host.queue), host.enabled)));
}

Gpu::Gpu(Gpu&&) noexcept = default;
Gpu& Gpu::operator=(Gpu&&) noexcept = default;
Gpu::~Gpu() = default;

std::string Gpu::device_name() const { return context_->info().name; }
std::string Gpu::driver() const { return context_->info().driver; }
bool Gpu::adopted() const { return context_->adopted(); }
const gpu::DeviceFeatures& Gpu::features() const { return context_->features(); }
std::vector<std::string> Gpu::validation_messages() const { return context_->validation_messages(); }

}  // namespace vircam
