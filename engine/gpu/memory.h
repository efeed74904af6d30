#pragma once
// Device memory sub-allocation. Debian 12 ships no Vulkan Memory Allocator package, so vircam has
// this small allocator instead: it takes large VkDeviceMemory blocks (64 MiB, or the request if
// larger, never more than maxMemoryAllocationSize) per memory type and places allocations in them
// first-fit, merging freed ranges back. Host-visible blocks stay mapped for their whole life.
//
// Alignment: each allocation honours its VkMemoryRequirements alignment, minStorageBufferOffset-
// Alignment for storage buffers, and nonCoherentAtomSize in non-coherent memory (so flush and
// invalidate ranges never reach a neighbour). bufferImageGranularity is honoured by never mixing
// linear resources (buffers) and optimal-tiling images in one block.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vircam::gpu {

// What memory is for; it picks the memory type (ChooseMemoryType).
enum class MemoryUsage {
  DeviceLocal,  // GPU-only data; DEVICE_LOCAL. On unified-memory devices (lavapipe, integrated
                // GPUs) that memory is host-visible too, and such buffers are mapped.
  Upload,       // staging for host -> device: HOST_VISIBLE | HOST_COHERENT, not cached
  Readback,     // staging for device -> host: HOST_VISIBLE, HOST_CACHED where there is such
};

std::string_view ToString(MemoryUsage usage);

// The memory type index for `usage` among the types allowed by `type_bits`, or nullopt if none of
// them can serve it (e.g. Upload with no host-visible type).
std::optional<uint32_t> ChooseMemoryType(const VkPhysicalDeviceMemoryProperties& properties,
                                         uint32_t type_bits, MemoryUsage usage);

// "128 MiB", "0.5 MiB", and the exact byte count where two decimals would hide a difference.
std::string FormatMiB(uint64_t bytes);

// Round `value` up to a multiple of `alignment` (a power of two).
constexpr uint64_t AlignUp(uint64_t value, uint64_t alignment) {
  return (value + alignment - 1) & ~(alignment - 1);
}

class Allocator;

// The move-only owner of one sub-allocation; destroying it returns the range to the allocator,
// which must outlive it.
class MemoryAllocation {
 public:
  MemoryAllocation() = default;
  MemoryAllocation(MemoryAllocation&& other) noexcept;
  MemoryAllocation& operator=(MemoryAllocation&& other) noexcept;
  MemoryAllocation(const MemoryAllocation&) = delete;
  MemoryAllocation& operator=(const MemoryAllocation&) = delete;
  ~MemoryAllocation();

  explicit operator bool() const noexcept { return memory_ != VK_NULL_HANDLE; }
  VkDeviceMemory memory() const noexcept { return memory_; }
  VkDeviceSize offset() const noexcept { return offset_; }  // in memory()
  VkDeviceSize size() const noexcept { return size_; }      // reserved bytes (>= requested)
  uint32_t memory_type() const noexcept { return memory_type_; }
  void* mapped() const noexcept { return mapped_; }  // at offset(); nullptr if not host-visible
  bool host_coherent() const noexcept { return coherent_; }

  // Make host writes visible to the device / device writes visible to the host, for the byte
  // range [offset, offset + size) of this allocation. No-ops in coherent memory.
  void Flush(VkDeviceSize offset = 0, VkDeviceSize size = VK_WHOLE_SIZE) const;
  void Invalidate(VkDeviceSize offset = 0, VkDeviceSize size = VK_WHOLE_SIZE) const;

 private:
  friend class Allocator;
  void reset() noexcept;
  VkMappedMemoryRange Range(VkDeviceSize offset, VkDeviceSize size) const;

  Allocator* allocator_ = nullptr;
  void* block_ = nullptr;  // the allocator's block this range lives in
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize offset_ = 0;
  VkDeviceSize size_ = 0;
  uint32_t memory_type_ = 0;
  void* mapped_ = nullptr;
  bool coherent_ = true;
};

struct AllocatorOptions {
  VkDeviceSize block_size = VkDeviceSize{64} << 20;
};

struct AllocatorStats {
  uint32_t block_count = 0;
  VkDeviceSize block_bytes = 0;  // VkDeviceMemory held
  uint32_t allocation_count = 0;
  VkDeviceSize allocated_bytes = 0;  // reserved by live allocations
  uint32_t free_range_count = 0;     // fragments of free space over all blocks
};

// Thread-safe. Not movable: allocations point back to it (Context keeps it at a fixed address).
class Allocator {
 public:
  Allocator(VkPhysicalDevice physical_device, VkDevice device, const AllocatorOptions& options = {});
  Allocator(const Allocator&) = delete;
  Allocator& operator=(const Allocator&) = delete;
  ~Allocator();

  struct Request {
    VkMemoryRequirements requirements{};
    MemoryUsage usage = MemoryUsage::DeviceLocal;
    VkDeviceSize extra_alignment = 1;  // e.g. minStorageBufferOffsetAlignment
    bool linear = true;                // false for optimal-tiling images
    std::string_view name = {};        // for error messages
  };
  // Throws std::runtime_error when no memory type fits or the size exceeds the device's limits,
  // VulkanError when the device is out of memory.
  MemoryAllocation Allocate(const Request& request);

  VkDevice device() const noexcept { return device_; }
  const VkPhysicalDeviceMemoryProperties& memory_properties() const noexcept { return properties_; }
  VkDeviceSize block_size() const noexcept { return block_size_; }
  VkDeviceSize max_allocation_size() const noexcept { return max_allocation_size_; }
  VkDeviceSize non_coherent_atom_size() const noexcept { return atom_size_; }
  AllocatorStats stats() const;

 private:
  friend class MemoryAllocation;
  struct Block;
  void Free(MemoryAllocation& allocation);
  std::unique_ptr<Block> NewBlock(uint32_t memory_type, VkDeviceSize size, bool linear,
                                  std::string_view name);

  VkDevice device_;
  VkPhysicalDeviceMemoryProperties properties_{};
  VkDeviceSize block_size_;
  VkDeviceSize max_allocation_size_;
  VkDeviceSize atom_size_;
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<Block>> blocks_;
};

}  // namespace vircam::gpu
