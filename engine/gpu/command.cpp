#include "engine/gpu/command.h"

#include <utility>

#include "engine/gpu/check.h"

namespace vircam::gpu {

CommandPool::CommandPool(VkDevice device, uint32_t queue_family, VkCommandPoolCreateFlags flags) {
  VkCommandPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  info.flags = flags;
  info.queueFamilyIndex = queue_family;
  VkCommandPool pool = VK_NULL_HANDLE;
  Check(vkCreateCommandPool(device, &info, nullptr, &pool), "vkCreateCommandPool");
  pool_ = UniqueCommandPool(device, pool);
}

CommandBuffer::CommandBuffer(const CommandPool& pool)
    : device_(pool.device()), pool_(pool.handle()) {
  VkCommandBufferAllocateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  info.commandPool = pool_;
  info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  info.commandBufferCount = 1;
  Check(vkAllocateCommandBuffers(device_, &info, &buffer_), "vkAllocateCommandBuffers");
}

CommandBuffer::CommandBuffer(CommandBuffer&& other) noexcept
    : device_(other.device_),
      pool_(other.pool_),
      buffer_(std::exchange(other.buffer_, VK_NULL_HANDLE)) {}

CommandBuffer& CommandBuffer::operator=(CommandBuffer&& other) noexcept {
  if (this != &other) {
    reset();
    device_ = other.device_;
    pool_ = other.pool_;
    buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
  }
  return *this;
}

CommandBuffer::~CommandBuffer() { reset(); }

void CommandBuffer::reset() noexcept {
  if (buffer_ != VK_NULL_HANDLE) {
    vkFreeCommandBuffers(device_, pool_, 1, &buffer_);
    buffer_ = VK_NULL_HANDLE;
  }
}

void CommandBuffer::Begin(VkCommandBufferUsageFlags flags) {
  VkCommandBufferBeginInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  info.flags = flags;
  Check(vkBeginCommandBuffer(buffer_, &info), "vkBeginCommandBuffer");
}

void CommandBuffer::End() { Check(vkEndCommandBuffer(buffer_), "vkEndCommandBuffer"); }

Fence::Fence(VkDevice device, bool signaled) {
  VkFenceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  info.flags = signaled ? VK_FENCE_CREATE_SIGNALED_BIT : 0;
  VkFence fence = VK_NULL_HANDLE;
  Check(vkCreateFence(device, &info, nullptr, &fence), "vkCreateFence");
  fence_ = UniqueFence(device, fence);
}

void Fence::Wait(uint64_t timeout_ns) const {
  VkFence fence = fence_.get();
  Check(vkWaitForFences(fence_.device(), 1, &fence, VK_TRUE, timeout_ns), "vkWaitForFences");
}

bool Fence::Signaled() const {
  VkResult r = vkGetFenceStatus(fence_.device(), fence_.get());
  if (r == VK_NOT_READY) return false;
  Check(r, "vkGetFenceStatus");
  return true;
}

void Fence::Reset() {
  VkFence fence = fence_.get();
  Check(vkResetFences(fence_.device(), 1, &fence), "vkResetFences");
}

void SubmitAndWait(VkDevice device, VkQueue queue, VkCommandBuffer command_buffer) {
  Fence fence(device);
  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &command_buffer;
  Check(vkQueueSubmit(queue, 1, &submit, fence.handle()), "vkQueueSubmit");
  // The fence must not be destroyed while the submission is pending, and the command buffer must
  // not be freed: if the wait fails (device lost), the Fence destructor still runs, which is
  // allowed then because a lost device has no pending work.
  fence.Wait();
}

void RecordSubmitAndWait(const CommandPool& pool, VkQueue queue,
                         const std::function<void(VkCommandBuffer)>& record) {
  CommandBuffer cmd(pool);
  cmd.Begin();
  record(cmd.handle());
  cmd.End();
  SubmitAndWait(pool.device(), queue, cmd.handle());
}

}  // namespace vircam::gpu
