#pragma once
// Move-only owners for command pools, command buffers and fences, and the one-time
// record -> submit -> wait sequence that Context::Submit uses.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>

#include "engine/gpu/handle.h"

namespace vircam::gpu {

class CommandPool {
 public:
  CommandPool() = default;
  // RESET_COMMAND_BUFFER so a recorded buffer can be re-recorded without resetting the pool.
  CommandPool(VkDevice device, uint32_t queue_family,
              VkCommandPoolCreateFlags flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);

  VkCommandPool handle() const noexcept { return pool_.get(); }
  VkDevice device() const noexcept { return pool_.device(); }

 private:
  UniqueCommandPool pool_;
};

// A primary command buffer, freed back to its pool on destruction; the pool must outlive it.
class CommandBuffer {
 public:
  CommandBuffer() = default;
  explicit CommandBuffer(const CommandPool& pool);
  CommandBuffer(CommandBuffer&& other) noexcept;
  CommandBuffer& operator=(CommandBuffer&& other) noexcept;
  CommandBuffer(const CommandBuffer&) = delete;
  CommandBuffer& operator=(const CommandBuffer&) = delete;
  ~CommandBuffer();

  VkCommandBuffer handle() const noexcept { return buffer_; }

  void Begin(VkCommandBufferUsageFlags flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT);
  void End();

 private:
  void reset() noexcept;

  VkDevice device_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer buffer_ = VK_NULL_HANDLE;
};

class Fence {
 public:
  Fence() = default;
  explicit Fence(VkDevice device, bool signaled = false);

  VkFence handle() const noexcept { return fence_.get(); }
  // Waits until signaled; throws VulkanError on device loss, or VK_TIMEOUT past timeout_ns.
  void Wait(uint64_t timeout_ns = UINT64_MAX) const;
  bool Signaled() const;
  void Reset();

 private:
  UniqueFence fence_;
};

// Submits one recorded command buffer to `queue` and blocks until it has finished executing.
// The caller synchronizes access to `queue` (Vulkan requires it to be externally synchronized).
void SubmitAndWait(VkDevice device, VkQueue queue, VkCommandBuffer command_buffer);

// Allocates a command buffer from `pool`, records it with `record`, submits it and waits. If
// `record` throws, nothing is submitted and the exception propagates.
void RecordSubmitAndWait(const CommandPool& pool, VkQueue queue,
                         const std::function<void(VkCommandBuffer)>& record);

}  // namespace vircam::gpu
