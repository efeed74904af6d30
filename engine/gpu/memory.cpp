#include "engine/gpu/memory.h"

#include <algorithm>
#include <bit>
#include <cstdio>
#include <map>
#include <new>
#include <stdexcept>
#include <utility>

#include "engine/gpu/check.h"

namespace vircam::gpu {

std::string_view ToString(MemoryUsage usage) {
  switch (usage) {
    case MemoryUsage::DeviceLocal:
      return "DeviceLocal";
    case MemoryUsage::Upload:
      return "Upload";
    case MemoryUsage::Readback:
      return "Readback";
  }
  return "?";
}

std::optional<uint32_t> ChooseMemoryType(const VkPhysicalDeviceMemoryProperties& properties,
                                         uint32_t type_bits, MemoryUsage usage) {
  // Types that need a feature or a special use vircam never asks for.
  constexpr VkMemoryPropertyFlags kExcluded =
      VK_MEMORY_PROPERTY_LAZILY_ALLOCATED_BIT | VK_MEMORY_PROPERTY_PROTECTED_BIT |
      VK_MEMORY_PROPERTY_DEVICE_COHERENT_BIT_AMD | VK_MEMORY_PROPERTY_DEVICE_UNCACHED_BIT_AMD;
  std::optional<uint32_t> best;
  int best_score = -1;
  for (uint32_t i = 0; i < properties.memoryTypeCount; ++i) {
    if ((type_bits & (1u << i)) == 0) continue;
    const VkMemoryPropertyFlags f = properties.memoryTypes[i].propertyFlags;
    if (f & kExcluded) continue;
    const bool device_local = f & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
    const bool host_visible = f & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
    const bool coherent = f & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    const bool cached = f & VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
    int score = 0;
    switch (usage) {
      case MemoryUsage::DeviceLocal:
        // Among device-local types prefer one the host cannot see: on discrete GPUs the
        // host-visible device-local heap (the PCIe BAR) is small and better left to staging.
        // On unified memory every device-local type is host-visible, which is fine.
        score = (device_local ? 4 : 0) + (host_visible ? 0 : 1);
        break;
      case MemoryUsage::Upload:
        // Write-combined system memory is the classic upload heap.
        if (!host_visible) continue;
        score = (coherent ? 8 : 0) + (cached ? 0 : 2) + (device_local ? 0 : 1);
        break;
      case MemoryUsage::Readback:
        // Reading uncached memory from the CPU is very slow, so cached wins over coherent.
        if (!host_visible) continue;
        score = (cached ? 8 : 0) + (coherent ? 2 : 0) + (device_local ? 0 : 1);
        break;
    }
    if (score > best_score) {  // ties keep the lower index, the driver's own preference order
      best_score = score;
      best = i;
    }
  }
  return best;
}

std::string FormatMiB(uint64_t bytes) {
  constexpr uint64_t kMiB = uint64_t{1} << 20;
  if (bytes % kMiB == 0) return std::to_string(bytes / kMiB) + " MiB";
  char text[64];
  std::snprintf(text, sizeof text, "%.2f MiB", static_cast<double>(bytes) / kMiB);
  std::string out = text;
  // "128.00 MiB" for 128 MiB + 1 byte would read as equal to a 128 MiB limit.
  if (out.find(".00 ") != std::string::npos) out += " (" + std::to_string(bytes) + " bytes)";
  return out;
}

namespace {
std::string Hex(uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%x", value);
  return text;
}
}  // namespace

// One VkDeviceMemory and its free ranges (offset -> size, ordered so neighbours can merge).
struct Allocator::Block {
  VkDevice device = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  uint32_t memory_type = 0;
  bool linear = true;
  bool coherent = true;
  std::byte* mapped = nullptr;
  std::map<VkDeviceSize, VkDeviceSize> free;
  uint32_t live = 0;
  VkDeviceSize used = 0;

  Block() = default;
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;
  // vkFreeMemory unmaps implicitly.
  ~Block() {
    if (memory != VK_NULL_HANDLE) vkFreeMemory(device, memory, nullptr);
  }

  // First fit: the lowest free range that holds `size` bytes at `alignment`.
  std::optional<VkDeviceSize> Place(VkDeviceSize bytes, VkDeviceSize alignment) {
    for (auto it = free.begin(); it != free.end(); ++it) {
      const VkDeviceSize start = it->first;
      const VkDeviceSize end = it->first + it->second;
      const VkDeviceSize aligned = AlignUp(start, alignment);
      if (aligned > end || end - aligned < bytes) continue;
      free.erase(it);
      if (aligned > start) free.emplace(start, aligned - start);
      if (aligned + bytes < end) free.emplace(aligned + bytes, end - (aligned + bytes));
      ++live;
      used += bytes;
      return aligned;
    }
    return std::nullopt;
  }

  // Returns [offset, offset + bytes) and merges it with free neighbours.
  void Release(VkDeviceSize offset, VkDeviceSize bytes) {
    --live;
    used -= bytes;
    auto next = free.lower_bound(offset);
    if (next != free.begin()) {
      auto prev = std::prev(next);
      if (prev->first + prev->second == offset) {
        offset = prev->first;
        bytes += prev->second;
        free.erase(prev);
      }
    }
    if (next != free.end() && offset + bytes == next->first) {
      bytes += next->second;
      free.erase(next);
    }
    free.emplace(offset, bytes);
  }
};

MemoryAllocation::MemoryAllocation(MemoryAllocation&& other) noexcept { *this = std::move(other); }

MemoryAllocation& MemoryAllocation::operator=(MemoryAllocation&& other) noexcept {
  if (this != &other) {
    reset();
    allocator_ = std::exchange(other.allocator_, nullptr);
    block_ = std::exchange(other.block_, nullptr);
    memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
    offset_ = std::exchange(other.offset_, 0);
    size_ = std::exchange(other.size_, 0);
    memory_type_ = std::exchange(other.memory_type_, 0);
    mapped_ = std::exchange(other.mapped_, nullptr);
    coherent_ = std::exchange(other.coherent_, true);
  }
  return *this;
}

MemoryAllocation::~MemoryAllocation() { reset(); }

void MemoryAllocation::reset() noexcept {
  if (allocator_ != nullptr) {
    allocator_->Free(*this);
    allocator_ = nullptr;
    block_ = nullptr;
    memory_ = VK_NULL_HANDLE;
    mapped_ = nullptr;
  }
}

VkMappedMemoryRange MemoryAllocation::Range(VkDeviceSize offset, VkDeviceSize size) const {
  if (offset > size_) throw std::out_of_range("flush/invalidate offset past the allocation");
  const VkDeviceSize atom = allocator_->non_coherent_atom_size();
  const VkDeviceSize first = offset_ + offset;
  VkDeviceSize last = offset_ + size_;
  if (size != VK_WHOLE_SIZE) last = std::min(last, AlignUp(first + size, atom));
  // Non-coherent allocations start and end on atom boundaries (Allocator::Allocate), so widening
  // the range to whole atoms stays inside this allocation.
  VkMappedMemoryRange range{};
  range.sType = VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE;
  range.memory = memory_;
  range.offset = first / atom * atom;
  range.size = last - range.offset;
  return range;
}

void MemoryAllocation::Flush(VkDeviceSize offset, VkDeviceSize size) const {
  if (coherent_ || mapped_ == nullptr) return;
  const VkMappedMemoryRange range = Range(offset, size);
  Check(vkFlushMappedMemoryRanges(allocator_->device(), 1, &range), "vkFlushMappedMemoryRanges");
}

void MemoryAllocation::Invalidate(VkDeviceSize offset, VkDeviceSize size) const {
  if (coherent_ || mapped_ == nullptr) return;
  const VkMappedMemoryRange range = Range(offset, size);
  Check(vkInvalidateMappedMemoryRanges(allocator_->device(), 1, &range),
        "vkInvalidateMappedMemoryRanges");
}

Allocator::Allocator(VkPhysicalDevice physical_device, VkDevice device,
                     const AllocatorOptions& options)
    : device_(device) {
  vkGetPhysicalDeviceMemoryProperties(physical_device, &properties_);
  VkPhysicalDeviceMaintenance3Properties maintenance3{};
  maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceProperties2 properties{};
  properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  properties.pNext = &maintenance3;
  vkGetPhysicalDeviceProperties2(physical_device, &properties);
  max_allocation_size_ = maintenance3.maxMemoryAllocationSize;
  atom_size_ = std::max<VkDeviceSize>(properties.properties.limits.nonCoherentAtomSize, 1);
  if (options.block_size == 0 || !std::has_single_bit(options.block_size)) {
    throw std::invalid_argument("AllocatorOptions::block_size must be a power of two");
  }
  block_size_ = std::min(options.block_size, max_allocation_size_);
}

Allocator::~Allocator() = default;  // blocks free their memory

std::unique_ptr<Allocator::Block> Allocator::NewBlock(uint32_t memory_type, VkDeviceSize size,
                                                      bool linear, std::string_view name) {
  const VkMemoryPropertyFlags flags = properties_.memoryTypes[memory_type].propertyFlags;
  auto block = std::make_unique<Block>();
  block->device = device_;
  block->memory_type = memory_type;
  block->linear = linear;
  block->coherent = (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
  block->size = block->coherent ? size : AlignUp(size, atom_size_);
  VkMemoryAllocateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  info.allocationSize = block->size;
  info.memoryTypeIndex = memory_type;
  const VkResult result = vkAllocateMemory(device_, &info, nullptr, &block->memory);
  if (result != VK_SUCCESS) {
    VkDeviceSize held = 0;
    for (const auto& b : blocks_) held += b->size;
    throw VulkanError(result, "vkAllocateMemory failed: " + ResultName(result) + " (a block of " +
                                  FormatMiB(block->size) + " in memory type " +
                                  std::to_string(memory_type) + " for \"" + std::string(name) +
                                  "\"; vircam already holds " + FormatMiB(held) + " in " +
                                  std::to_string(blocks_.size()) + " blocks)");
  }
  if (flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
    void* pointer = nullptr;
    Check(vkMapMemory(device_, block->memory, 0, VK_WHOLE_SIZE, 0, &pointer), "vkMapMemory");
    block->mapped = static_cast<std::byte*>(pointer);
  }
  block->free.emplace(0, block->size);
  return block;
}

MemoryAllocation Allocator::Allocate(const Request& request) {
  // Built with += because GCC 12 gives a false -Wrestrict for "literal" + std::string&&.
  std::string quoted = "\"";
  quoted.append(request.name).append("\"");
  const std::optional<uint32_t> type =
      ChooseMemoryType(properties_, request.requirements.memoryTypeBits, request.usage);
  if (!type) {
    throw std::runtime_error("no memory type can hold " + quoted + " as " +
                             std::string(ToString(request.usage)) + " memory (allowed types " +
                             Hex(request.requirements.memoryTypeBits) + ")");
  }
  const VkMemoryType& memory_type = properties_.memoryTypes[*type];
  const bool host_visible = memory_type.propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
  const bool coherent = memory_type.propertyFlags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  VkDeviceSize alignment =
      std::max<VkDeviceSize>({request.requirements.alignment, request.extra_alignment, 1});
  VkDeviceSize size = request.requirements.size;
  if (host_visible && !coherent) {
    alignment = std::max(alignment, atom_size_);
    size = AlignUp(size, atom_size_);
  }
  if (!std::has_single_bit(alignment)) {
    throw std::invalid_argument("alignment " + std::to_string(alignment) + " for " + quoted +
                                " is not a power of two");
  }
  if (size == 0) throw std::invalid_argument("cannot allocate 0 bytes for " + quoted);
  if (size > max_allocation_size_) {
    throw std::runtime_error(quoted + " needs " + FormatMiB(size) +
                             " in one allocation, more than this device's "
                             "maxMemoryAllocationSize (" +
                             FormatMiB(max_allocation_size_) + ")");
  }
  const VkDeviceSize heap_size = properties_.memoryHeaps[memory_type.heapIndex].size;
  if (size > heap_size) {
    throw std::runtime_error(quoted + " needs " + FormatMiB(size) + ", more than memory heap " +
                             std::to_string(memory_type.heapIndex) + " holds (" +
                             FormatMiB(heap_size) + ")");
  }

  std::lock_guard lock(mutex_);
  auto make = [&](Block& block, VkDeviceSize offset) {
    MemoryAllocation a;
    a.allocator_ = this;
    a.block_ = &block;
    a.memory_ = block.memory;
    a.offset_ = offset;
    a.size_ = size;
    a.memory_type_ = *type;
    a.mapped_ = block.mapped != nullptr ? block.mapped + offset : nullptr;
    a.coherent_ = block.coherent;
    return a;
  };
  for (const auto& block : blocks_) {
    if (block->memory_type != *type || block->linear != request.linear) continue;
    if (auto offset = block->Place(size, alignment)) return make(*block, *offset);
  }
  // Large requests get a block of their own; if a standard block does not fit in what is left of
  // the heap, try one just big enough.
  std::unique_ptr<Block> block;
  const VkDeviceSize standard = std::min(block_size_, heap_size);
  if (size < standard) {
    try {
      block = NewBlock(*type, standard, request.linear, request.name);
    } catch (const VulkanError& e) {
      if (e.result() != VK_ERROR_OUT_OF_DEVICE_MEMORY && e.result() != VK_ERROR_OUT_OF_HOST_MEMORY)
        throw;
    }
  }
  if (!block) block = NewBlock(*type, size, request.linear, request.name);
  const std::optional<VkDeviceSize> offset = block->Place(size, alignment);  // offset 0: fits
  blocks_.push_back(std::move(block));
  return make(*blocks_.back(), *offset);
}

void Allocator::Free(MemoryAllocation& allocation) {
  std::lock_guard lock(mutex_);
  auto* block = static_cast<Block*>(allocation.block_);
  try {
    block->Release(allocation.offset_, allocation.size_);
  } catch (const std::bad_alloc&) {
    // Out of host memory for a map node: the range stays lost until the block is freed, which is
    // better than failing in a destructor.
    return;
  }
  if (block->live != 0) return;
  // One empty standard block of each kind is kept, so a loop that creates and destroys buffers
  // does not allocate (and the kernel zero and fault in) fresh device memory every time, even
  // while long-lived buffers (remap plans, resident inputs) hold other blocks.
  const auto empty_same_kind = std::count_if(blocks_.begin(), blocks_.end(), [&](const auto& b) {
    return b->memory_type == block->memory_type && b->linear == block->linear && b->live == 0 &&
           b->size <= block_size_;
  });
  if (empty_same_kind > 1 || block->size > block_size_) {
    std::erase_if(blocks_, [&](const auto& b) { return b.get() == block; });
  }
}

AllocatorStats Allocator::stats() const {
  std::lock_guard lock(mutex_);
  AllocatorStats s;
  for (const auto& b : blocks_) {
    ++s.block_count;
    s.block_bytes += b->size;
    s.allocation_count += b->live;
    s.allocated_bytes += b->used;
    s.free_range_count += static_cast<uint32_t>(b->free.size());
  }
  return s;
}

}  // namespace vircam::gpu
