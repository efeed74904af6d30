#pragma once
// Compute pipelines whose set 0 holds storage buffers 0..N-1, descriptor sets for them, and the
// record helpers (Dispatch, barriers) that kernels in engine/ops use.
//
//   ComputePipeline fill(ctx, {.spirv = FindShader("test_fill"), .storage_buffers = 1,
//                              .push_constant_bytes = 8, .specialization = {{0, 7}}});
//   DescriptorArena arena(ctx);
//   DescriptorSet set = arena.Allocate(fill);
//   set.Bind(0, buffer);
//   ctx.Submit([&](VkCommandBuffer cmd) {
//     Dispatch(cmd, fill, set, push, DivUp(n, 64), 1, 1);
//     ComputeToHostBarrier(cmd);
//   });
#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "engine/gpu/handle.h"

namespace vircam::gpu {

class Buffer;
class BufferView;
class Context;

struct ComputePipelineDesc {
  std::span<const uint32_t> spirv = {};  // only read while the pipeline is created
  uint32_t storage_buffers = 0;     // bindings 0..storage_buffers-1 of set 0
  // Uniform buffers follow: bindings storage_buffers..storage_buffers+uniform_buffers-1. Small
  // per-dispatch parameters belong there: CPU drivers (lavapipe) load storage-buffer fields per
  // invocation, but uniform-buffer fields once.
  uint32_t uniform_buffers = 0;
  // Then uniform texel buffers (samplerBuffer / usamplerBuffer), then storage texel buffers
  // (imageBuffer / uimageBuffer), both bound with a BufferView.
  uint32_t texel_buffers = 0;
  uint32_t storage_texel_buffers = 0;
  uint32_t push_constant_bytes = 0;  // a multiple of 4, at most maxPushConstantsSize
  // Specialization constants: (constant_id, 4-byte value); use std::bit_cast for floats.
  std::vector<std::pair<uint32_t, uint32_t>> specialization = {};
  std::string name = {};  // shown in errors and validation messages
};

// Move-only; must be destroyed before its Context.
class ComputePipeline {
 public:
  ComputePipeline() = default;
  ComputePipeline(Context& context, const ComputePipelineDesc& desc);

  VkPipeline handle() const noexcept { return pipeline_.get(); }
  VkPipelineLayout layout() const noexcept { return layout_.get(); }
  VkDescriptorSetLayout set_layout() const noexcept { return set_layout_.get(); }
  uint32_t storage_buffers() const noexcept { return storage_buffers_; }
  uint32_t uniform_buffers() const noexcept { return uniform_buffers_; }
  uint32_t texel_buffers() const noexcept { return texel_buffers_; }
  uint32_t storage_texel_buffers() const noexcept { return storage_texel_buffers_; }
  uint32_t binding_count() const noexcept {
    return storage_buffers_ + uniform_buffers_ + texel_buffers_ + storage_texel_buffers_;
  }
  uint32_t push_constant_bytes() const noexcept { return push_constant_bytes_; }
  const std::string& name() const noexcept { return name_; }
  const uint32_t* max_group_count() const noexcept { return max_group_count_; }

 private:
  // The shader module is needed only while the pipeline is created, so it is not kept.
  UniqueDescriptorSetLayout set_layout_;
  UniquePipelineLayout layout_;
  UniquePipeline pipeline_;
  uint32_t storage_buffers_ = 0;
  uint32_t uniform_buffers_ = 0;
  uint32_t texel_buffers_ = 0;
  uint32_t storage_texel_buffers_ = 0;
  uint32_t push_constant_bytes_ = 0;
  uint32_t max_group_count_[3] = {0, 0, 0};
  std::string name_;
};

// A descriptor set for one pipeline's layout. It does not own the VkDescriptorSet: its
// DescriptorArena does, until the arena is reset or destroyed.
class DescriptorSet {
 public:
  DescriptorSet() = default;

  // Points binding `binding` at [offset, offset + range) of `buffer` (range VK_WHOLE_SIZE: to the
  // end). Throws if the binding does not exist, the buffer has no storage usage, the offset is
  // not a multiple of minStorageBufferOffsetAlignment, the range is outside the buffer, or it is
  // larger than maxStorageBufferRange (see RequireStorageRange). Uniform-buffer bindings check
  // UNIFORM_BUFFER usage, minUniformBufferOffsetAlignment and maxUniformBufferRange instead.
  DescriptorSet& Bind(uint32_t binding, const Buffer& buffer, VkDeviceSize offset = 0,
                      VkDeviceSize range = VK_WHOLE_SIZE);

  // Points texel-buffer binding `binding` (uniform or storage) at `view`.
  DescriptorSet& Bind(uint32_t binding, const BufferView& view);

  VkDescriptorSet handle() const noexcept { return set_; }
  bool complete() const noexcept;  // every binding has been bound

 private:
  friend class DescriptorArena;
  // Copies, not pointers, so moving the Context or the pipeline cannot leave them dangling.
  VkDevice device_ = VK_NULL_HANDLE;
  VkDeviceSize min_offset_alignment_ = 1;
  VkDeviceSize max_range_ = 0;
  uint32_t storage_buffers_ = 0;  // bindings at or past this one are uniform buffers,
  uint32_t buffer_bindings_ = 0;  // and at or past this one texel buffers,
  uint32_t storage_texel_first_ = 0;  // of which these on are storage texel buffers
  VkDeviceSize min_uniform_offset_alignment_ = 1;
  VkDeviceSize max_uniform_range_ = 0;
  std::string pipeline_name_;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  std::vector<bool> bound_;
};

// Owns descriptor pools and hands out sets from them; Reset() recycles every set at once (after
// the submissions that use them have finished). Grows by another pool when one is full.
// Not thread-safe: use one arena per thread.
class DescriptorArena {
 public:
  DescriptorArena() = default;
  explicit DescriptorArena(Context& context, uint32_t sets_per_pool = 64);

  DescriptorSet Allocate(const ComputePipeline& pipeline);
  void Reset();

 private:
  void AddPool(const ComputePipeline& pipeline);

  Context* context_ = nullptr;
  uint32_t sets_per_pool_ = 0;
  std::vector<UniqueDescriptorPool> pools_;
  size_t current_ = 0;  // pools before it are full
};

// Binds `pipeline` and `set`, pushes `push_size` bytes of push constants and dispatches
// gx × gy × gz workgroups. Throws std::invalid_argument if push_size differs from the pipeline's
// push_constant_bytes or a count exceeds maxComputeWorkGroupCount. `set` may be VK_NULL_HANDLE
// for a pipeline without storage buffers.
void Dispatch(VkCommandBuffer cmd, const ComputePipeline& pipeline, VkDescriptorSet set,
              const void* push, uint32_t push_size, uint32_t gx, uint32_t gy, uint32_t gz);
// The same, and also throws if a binding of `set` was never bound.
void Dispatch(VkCommandBuffer cmd, const ComputePipeline& pipeline, const DescriptorSet& set,
              const void* push, uint32_t push_size, uint32_t gx, uint32_t gy, uint32_t gz);

template <class Push>
void Dispatch(VkCommandBuffer cmd, const ComputePipeline& pipeline, const DescriptorSet& set,
              const Push& push, uint32_t gx, uint32_t gy, uint32_t gz) {
  static_assert(std::is_trivially_copyable_v<Push>, "push constants are copied byte for byte");
  Dispatch(cmd, pipeline, set, &push, static_cast<uint32_t>(sizeof(Push)), gx, gy, gz);
}

// Workgroups needed to cover `items` with `local_size` invocations each.
constexpr uint32_t DivUp(uint64_t items, uint32_t local_size) {
  return static_cast<uint32_t>((items + local_size - 1) / local_size);
}

// The stride of shaders/shared/tile_order.h for `rows` rows of workgroups: the first integer at or
// above rows / golden ratio that is coprime with rows (1 for rows <= 2), so g -> g * stride mod rows
// is a permutation whose runs of consecutive g fall evenly over [0, rows).
constexpr uint32_t SpreadStride(uint32_t rows) {
  if (rows <= 2) return 1;
  auto gcd = [](uint32_t a, uint32_t b) {
    while (b != 0) {
      const uint32_t t = a % b;
      a = b, b = t;
    }
    return a;
  };
  uint32_t s = static_cast<uint32_t>(rows * 0.6180339887);
  while (gcd(s, rows) != 1) ++s;
  return s;
}

// A global memory barrier: writes in src_stage/src_access become visible to dst_stage/dst_access.
void PipelineBarrier(VkCommandBuffer cmd, VkPipelineStageFlags src_stage, VkAccessFlags src_access,
                     VkPipelineStageFlags dst_stage, VkAccessFlags dst_access);
// Kernel writes -> a later kernel's reads and writes.
void ComputeToComputeBarrier(VkCommandBuffer cmd);
// Kernel writes -> vkCmdCopyBuffer reads (e.g. a download through staging).
void ComputeToTransferBarrier(VkCommandBuffer cmd);
// Kernel writes -> the host reading mapped memory after the fence.
void ComputeToHostBarrier(VkCommandBuffer cmd);
// Kernel writes -> DownloadFromBuffer, whichever path it takes (mapped reads or a staging copy).
void ComputeToDownloadBarrier(VkCommandBuffer cmd);

// One job of a per-pixel kernel: its pipeline and descriptor set, and the pixels it covers.
struct PixelJob {
  const ComputePipeline* pipeline = nullptr;
  DescriptorSet set;
  uint32_t width = 0, height = 0;
};
// Records every job's dispatch, in workgroups of tile_x x tile_y pixels, then
// ComputeToDownloadBarrier: a batch of the per-pixel ray kernels (engine/ops/raycast.cpp, render.cpp).
void DispatchPixelJobs(VkCommandBuffer cmd, std::span<const PixelJob> jobs, uint32_t tile_x, uint32_t tile_y);
// vkCmdCopyBuffer / vkCmdFillBuffer writes -> kernel reads.
void TransferToComputeBarrier(VkCommandBuffer cmd);

}  // namespace vircam::gpu
