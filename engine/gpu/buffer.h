#pragma once
// Buffers: a VkBuffer with its sub-allocated memory, created from a BufferDesc, plus upload and
// download helpers that write mapped memory directly or go through a staging buffer.
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "engine/gpu/handle.h"
#include "engine/gpu/memory.h"

namespace vircam::gpu {

class Context;

struct BufferDesc {
  VkDeviceSize size = 0;  // bytes, > 0
  // What the buffer is bound as. TRANSFER_SRC and TRANSFER_DST are always added, so every buffer
  // can take part in UploadToBuffer / DownloadFromBuffer whichever path they take.
  VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  MemoryUsage memory = MemoryUsage::DeviceLocal;
  std::string name = {};  // shown in errors and validation messages
};

// Move-only; must be destroyed before the Context it was created from.
class Buffer {
 public:
  Buffer() = default;
  Buffer(Context& context, const BufferDesc& desc);
  Buffer(Buffer&&) noexcept = default;
  // Destroys this VkBuffer before returning its memory, as the destructor does.
  Buffer& operator=(Buffer&& other) noexcept {
    if (this != &other) {
      buffer_.reset();
      imported_ = std::move(other.imported_);
      import_count_ = std::move(other.import_count_);
      imported_host_ = other.imported_host_;
      memory_ = std::move(other.memory_);
      buffer_ = std::move(other.buffer_);
      size_ = other.size_;
      usage_ = other.usage_;
      memory_usage_ = other.memory_usage_;
      name_ = std::move(other.name_);
    }
    return *this;
  }

  // A buffer over `size` bytes of the caller's memory at `host` (VK_EXT_external_memory_host): the
  // device reads and writes those bytes themselves, with no staging copy. Both must be multiples
  // of context.host_import_alignment(); the memory must stay allocated until the Buffer is
  // destroyed. nullopt where the device cannot import it (no extension, misaligned, no coherent
  // memory type for that memory, or the driver refuses): the caller then copies, as before.
  // mapped() is `host`. LiveHostImports() counts the imported buffers alive in the process.
  static std::optional<Buffer> ImportHost(Context& context, void* host, VkDeviceSize size, VkBufferUsageFlags usage,
                                          std::string name);
  bool imported() const noexcept { return static_cast<bool>(imported_); }

  VkBuffer handle() const noexcept { return buffer_.get(); }
  VkDeviceSize size() const noexcept { return size_; }  // as asked for in BufferDesc
  VkBufferUsageFlags usage() const noexcept { return usage_; }
  MemoryUsage memory_usage() const noexcept { return memory_usage_; }
  const std::string& name() const noexcept { return name_; }
  const MemoryAllocation& memory() const noexcept { return memory_; }

  // The buffer's bytes in host memory, or nullptr where the memory is not host-visible. Device-
  // local buffers are mapped on unified-memory devices (lavapipe, integrated GPUs).
  void* mapped() const noexcept { return imported_ ? imported_host_ : memory_.mapped(); }
  bool host_coherent() const noexcept { return imported_ ? true : memory_.host_coherent(); }
  // The mapped bytes as T (size() / sizeof(T) elements). Throws std::logic_error if unmapped.
  template <class T>
  std::span<T> map_as() const {
    if (mapped() == nullptr) {
      throw std::logic_error("buffer \"" + name_ + "\" is not host-visible; it cannot be mapped");
    }
    return {static_cast<T*>(mapped()), static_cast<size_t>(size_ / sizeof(T))};
  }

  // After host writes / before host reads of mapped memory: no-ops where memory is coherent.
  void flush(VkDeviceSize offset = 0, VkDeviceSize size = VK_WHOLE_SIZE) const {
    if (!imported_) memory_.Flush(offset, size);  // imported memory is coherent (ImportHost)
  }
  void invalidate(VkDeviceSize offset = 0, VkDeviceSize size = VK_WHOLE_SIZE) const {
    if (!imported_) memory_.Invalidate(offset, size);
  }

 private:
  // Counts itself in LiveHostImports while it holds imported memory.
  struct ImportCount {
    ImportCount() = default;
    explicit ImportCount(bool on);
    ImportCount(ImportCount&& o) noexcept : on_(std::exchange(o.on_, false)) {}
    ImportCount& operator=(ImportCount&& o) noexcept;
    ~ImportCount();
    bool on_ = false;
  };
  // The memory outlives the VkBuffer bound to it: members are destroyed in reverse order.
  MemoryAllocation memory_;
  UniqueDeviceMemory imported_;  // instead of memory_, for ImportHost
  ImportCount import_count_;
  void* imported_host_ = nullptr;
  UniqueBuffer buffer_;
  VkDeviceSize size_ = 0;
  VkBufferUsageFlags usage_ = 0;
  MemoryUsage memory_usage_ = MemoryUsage::DeviceLocal;
  std::string name_;
};

// Buffers over imported host memory (Buffer::ImportHost) alive now, in the whole process: tests
// check that every one is released.
size_t LiveHostImports();
// Buffers over imported host memory made so far in the process (tests: the path was taken).
size_t HostImportsMade();

// A typed view of a buffer's bytes, bound as a uniform texel buffer (texelFetch on a
// samplerBuffer) or a storage texel buffer (imageLoad / imageStore on an imageBuffer). Kernels
// read and write images this way: CPU drivers (lavapipe) turn storage-buffer loads and stores
// into a loop over lanes, texel fetches and image stores into vector code, and
// maxTexelBufferElements (128 Mi texels on lavapipe, i.e. 512 MiB of R32_UINT) is far above
// maxStorageBufferRange. The buffer needs UNIFORM_ or STORAGE_TEXEL_BUFFER usage and must
// outlive the view.
class BufferView {
 public:
  BufferView() = default;
  // Throws std::runtime_error if the range has more texels than maxTexelBufferElements, and
  // std::invalid_argument for a buffer without UNIFORM_TEXEL_BUFFER usage.
  BufferView(Context& context, const Buffer& buffer, VkFormat format, uint32_t texel_bytes,
             VkDeviceSize offset = 0, VkDeviceSize range = VK_WHOLE_SIZE);
  VkBufferView handle() const noexcept { return view_.get(); }
  const std::string& name() const noexcept { return name_; }

 private:
  UniqueBufferView view_;
  std::string name_;
};

// A device-local buffer of `words` 32-bit words and its R32_UINT view: a kernel's per-pixel output
// (a storage texel buffer), read back with DownloadFromBuffer(ctx, buffer, ...).
struct OutputTexels {
  Buffer buffer;
  BufferView view;
};
OutputTexels MakeOutputTexels(Context& context, uint64_t words, const std::string& name);
// The same output written straight into the caller's memory: `into`'s pages imported
// (Buffer::ImportHost) and viewed from `into`'s first byte for `words` words, so the kernel writes
// those bytes itself and nothing is downloaded. nullopt where that cannot be (no import support,
// `into` shorter than words * 4 bytes, or starting at an offset in its page that is not a multiple
// of minTexelBufferOffsetAlignment): the caller then uses MakeOutputTexels and downloads.
std::optional<OutputTexels> ImportOutputTexels(Context& context, std::span<std::byte> into, uint64_t words, const std::string& name);

// Throws std::runtime_error("<what> needs N texels of a texel buffer, more than this device's
// maxTexelBufferElements (M)") when `texels` cannot be viewed as one texel buffer.
void RequireTexelBufferElements(const Context& context, uint64_t texels, std::string_view what);

// Throws std::runtime_error("<what> needs a storage buffer of N MiB, more than this device's
// maxStorageBufferRange (M MiB)") when `bytes` cannot be bound as one storage buffer range.
void RequireStorageRange(const Context& context, uint64_t bytes, std::string_view what);
// The same check against a limit given directly.
void RequireStorageRange(uint64_t max_storage_buffer_range, uint64_t bytes, std::string_view what);

// How UploadToBuffer / DownloadFromBuffer move bytes. Auto writes or reads mapped memory directly
// when the buffer is host-visible; Staging always copies through a temporary buffer with
// vkCmdCopyBuffer (to test that path on unified-memory devices, or to compare the two).
enum class TransferPath { Auto, Staging };

// Copies `src` into `dst` at `dst_offset` and returns when the device can see it. Throws
// std::out_of_range if it does not fit.
void UploadToBuffer(Context& context, const Buffer& dst, std::span<const std::byte> src,
                    VkDeviceSize dst_offset = 0, TransferPath path = TransferPath::Auto);

// As UploadToBuffer, but `write` puts the `size` bytes in place itself, once, during the call:
// into dst's mapped memory where Auto finds it host-visible, else into a host-visible staging
// buffer (pinned memory the device copies from), so the bytes are written once either way — a
// decoder writes straight into what the copy reads, with no host vector between them.
void UploadToBufferWith(Context& context, const Buffer& dst, VkDeviceSize size, const std::function<void(std::byte*)>& write,
                        VkDeviceSize dst_offset = 0, TransferPath path = TransferPath::Auto);

// Copies dst.size() bytes from `src` at `src_offset` into `dst`, after all submitted work has
// finished (Context::Submit waits). Throws std::out_of_range if the range is outside `src`.
void DownloadFromBuffer(Context& context, const Buffer& src, std::span<std::byte> dst,
                        VkDeviceSize src_offset = 0, TransferPath path = TransferPath::Auto);

// One uniform block per job (remap, raycast, render: one descriptor set each) in one buffer, each at
// a multiple of `stride`: the block's size rounded up to minUniformBufferOffsetAlignment (at least
// 16), as vkUpdateDescriptorSets requires of uniform-buffer offsets.
struct UniformBlocks {
  Buffer buffer;
  VkDeviceSize stride = 0;
  VkDeviceSize offset(size_t i) const noexcept { return stride * i; }
};
// `count` blocks of `block_size` bytes each, packed in `blocks`; zero blocks give one stride of
// zeros (a buffer may not be empty).
UniformBlocks UploadUniformBlocks(Context& context, std::span<const std::byte> blocks, size_t block_size,
                                  std::string name);
template <class T>
UniformBlocks UploadUniformBlocks(Context& context, std::span<const T> blocks, std::string name) {
  return UploadUniformBlocks(context, std::as_bytes(blocks), sizeof(T), std::move(name));
}

}  // namespace vircam::gpu
