#include "engine/gpu/buffer.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <vector>

#include "engine/gpu/check.h"
#include "engine/gpu/context.h"
#include "engine/gpu/pipeline.h"

namespace vircam::gpu {

Buffer::Buffer(Context& context, const BufferDesc& desc)
    : size_(desc.size),
      usage_(desc.usage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT),
      memory_usage_(desc.memory),
      name_(desc.name) {
  if (desc.size == 0) throw std::invalid_argument("buffer \"" + name_ + "\" has size 0");
  VkBufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  info.size = size_;
  info.usage = usage_;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer buffer = VK_NULL_HANDLE;
  Check(vkCreateBuffer(context.device(), &info, nullptr, &buffer), "vkCreateBuffer");
  buffer_ = UniqueBuffer(context.device(), buffer);

  VkMemoryRequirements requirements{};
  vkGetBufferMemoryRequirements(context.device(), buffer, &requirements);
  Allocator::Request request;
  request.requirements = requirements;
  request.usage = desc.memory;
  // So that any offset this buffer is bound at can also start at the memory's own alignment.
  if (usage_ & VK_BUFFER_USAGE_STORAGE_BUFFER_BIT) {
    request.extra_alignment = context.limits().minStorageBufferOffsetAlignment;
  }
  request.name = name_;
  memory_ = context.allocator().Allocate(request);
  Check(vkBindBufferMemory(context.device(), buffer, memory_.memory(), memory_.offset()),
        "vkBindBufferMemory");
  context.SetObjectName(VK_OBJECT_TYPE_BUFFER, reinterpret_cast<uint64_t>(buffer), name_);
}

namespace {
std::atomic<size_t> g_live_host_imports{0}, g_host_imports_made{0};
}  // namespace

Buffer::ImportCount::ImportCount(bool on) : on_(on) {
  if (on_) g_live_host_imports++, g_host_imports_made++;
}
Buffer::ImportCount& Buffer::ImportCount::operator=(ImportCount&& o) noexcept {
  if (this != &o) {
    if (on_) g_live_host_imports--;
    on_ = std::exchange(o.on_, false);
  }
  return *this;
}
Buffer::ImportCount::~ImportCount() {
  if (on_) g_live_host_imports--;
}

size_t LiveHostImports() { return g_live_host_imports.load(); }
size_t HostImportsMade() { return g_host_imports_made.load(); }

std::optional<Buffer> Buffer::ImportHost(Context& context, void* host, VkDeviceSize size, VkBufferUsageFlags usage,
                                         std::string name) {
  const VkDeviceSize a = context.host_import_alignment();
  if (a == 0 || host == nullptr || size == 0 || reinterpret_cast<uintptr_t>(host) % a != 0 || size % a != 0) return std::nullopt;
  const uint32_t host_types = context.HostPointerMemoryTypes(host);
  if (host_types == 0) return std::nullopt;

  Buffer b;
  b.size_ = size;
  b.usage_ = usage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  b.memory_usage_ = MemoryUsage::DeviceLocal;
  b.name_ = std::move(name);
  VkExternalMemoryBufferCreateInfo external{};
  external.sType = VK_STRUCTURE_TYPE_EXTERNAL_MEMORY_BUFFER_CREATE_INFO;
  external.handleTypes = VK_EXTERNAL_MEMORY_HANDLE_TYPE_HOST_ALLOCATION_BIT_EXT;
  VkBufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  info.pNext = &external;
  info.size = size;
  info.usage = b.usage_;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer buffer = VK_NULL_HANDLE;
  if (vkCreateBuffer(context.device(), &info, nullptr, &buffer) != VK_SUCCESS) return std::nullopt;
  b.buffer_ = UniqueBuffer(context.device(), buffer);
  VkMemoryRequirements requirements{};
  vkGetBufferMemoryRequirements(context.device(), buffer, &requirements);
  if (requirements.size > size) return std::nullopt;
  // Coherent memory only: the caller reads the bytes after Submit with no invalidate.
  const VkPhysicalDeviceMemoryProperties& mp = context.allocator().memory_properties();
  std::optional<uint32_t> type;
  for (uint32_t t = 0; t < mp.memoryTypeCount && !type; ++t)
    if ((requirements.memoryTypeBits & host_types) >> t & 1u &&
        mp.memoryTypes[t].propertyFlags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)
      type = t;
  if (!type) return std::nullopt;
  VkImportMemoryHostPointerInfoEXT import{};
  import.sType = VK_STRUCTURE_TYPE_IMPORT_MEMORY_HOST_POINTER_INFO_EXT;
  import.handleType = VK_EXTERNAL_MEMORY_HANDLE_TYPE_HOST_ALLOCATION_BIT_EXT;
  import.pHostPointer = host;
  VkMemoryAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  alloc.pNext = &import;
  alloc.allocationSize = size;
  alloc.memoryTypeIndex = *type;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  if (vkAllocateMemory(context.device(), &alloc, nullptr, &memory) != VK_SUCCESS) return std::nullopt;
  b.imported_ = UniqueDeviceMemory(context.device(), memory);
  if (vkBindBufferMemory(context.device(), buffer, memory, 0) != VK_SUCCESS) return std::nullopt;
  b.imported_host_ = host;
  b.import_count_ = ImportCount(true);
  context.SetObjectName(VK_OBJECT_TYPE_BUFFER, reinterpret_cast<uint64_t>(buffer), b.name_);
  return b;
}

void RequireStorageRange(const Context& context, uint64_t bytes, std::string_view what) {
  RequireStorageRange(context.info().max_storage_buffer_range, bytes, what);
}

void RequireStorageRange(uint64_t limit, uint64_t bytes, std::string_view what) {
  if (bytes > limit) {
    throw std::runtime_error(std::string(what) + " needs a storage buffer of " + FormatMiB(bytes) +
                             ", more than this device's maxStorageBufferRange (" +
                             FormatMiB(limit) + ")");
  }
}

namespace {

void CheckRange(const Buffer& buffer, VkDeviceSize offset, size_t bytes, const char* what) {
  if (offset > buffer.size() || bytes > buffer.size() - offset) {
    throw std::out_of_range(std::string(what) + " of " + std::to_string(bytes) +
                            " bytes at offset " + std::to_string(offset) + " does not fit buffer \"" +
                            buffer.name() + "\" of " + std::to_string(buffer.size()) + " bytes");
  }
}

}  // namespace

void UploadToBuffer(Context& context, const Buffer& dst, std::span<const std::byte> src,
                    VkDeviceSize dst_offset, TransferPath path) {
  UploadToBufferWith(context, dst, src.size(), [&](std::byte* to) { std::memcpy(to, src.data(), src.size()); }, dst_offset, path);
}

void UploadToBufferWith(Context& context, const Buffer& dst, VkDeviceSize size, const std::function<void(std::byte*)>& write,
                        VkDeviceSize dst_offset, TransferPath path) {
  CheckRange(dst, dst_offset, size, "upload");
  if (size == 0) return;
  if (path == TransferPath::Auto && dst.mapped() != nullptr) {
    write(static_cast<std::byte*>(dst.mapped()) + dst_offset);
    dst.flush(dst_offset, size);  // a later vkQueueSubmit makes host writes visible
    return;
  }
  Buffer staging(context, {.size = size,
                           .usage = VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                           .memory = MemoryUsage::Upload,
                           .name = "upload staging for " + dst.name()});
  write(static_cast<std::byte*>(staging.mapped()));
  staging.flush();
  context.Submit([&](VkCommandBuffer cmd) {
    // Earlier work on dst (kernels reading or writing it) comes before this copy overwrites it.
    PipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                    VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
    const VkBufferCopy region{0, dst_offset, size};
    vkCmdCopyBuffer(cmd, staging.handle(), dst.handle(), 1, &region);
    // Barriers order commands across submissions on one queue, so later kernels see the copy.
    PipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                    VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                        VK_ACCESS_TRANSFER_READ_BIT);
  });
}

void DownloadFromBuffer(Context& context, const Buffer& src, std::span<std::byte> dst,
                        VkDeviceSize src_offset, TransferPath path) {
  CheckRange(src, src_offset, dst.size(), "download");
  if (dst.empty()) return;
  if (path == TransferPath::Auto && src.mapped() != nullptr) {
    src.invalidate(src_offset, dst.size());
    std::memcpy(dst.data(), static_cast<const std::byte*>(src.mapped()) + src_offset, dst.size());
    return;
  }
  Buffer staging(context, {.size = dst.size(),
                           .usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                           .memory = MemoryUsage::Readback,
                           .name = "readback staging for " + src.name()});
  context.Submit([&](VkCommandBuffer cmd) {
    // Kernels or copies that wrote src in earlier submissions come before this read.
    PipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                    VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
    const VkBufferCopy region{src_offset, 0, dst.size()};
    vkCmdCopyBuffer(cmd, src.handle(), staging.handle(), 1, &region);
    PipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  });
  staging.invalidate();
  std::memcpy(dst.data(), staging.mapped(), dst.size());
}

BufferView::BufferView(Context& context, const Buffer& buffer, VkFormat format, uint32_t texel_bytes,
                       VkDeviceSize offset, VkDeviceSize range)
    : name_(buffer.name()) {
  if (!(buffer.usage() & (VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT))) {
    throw std::invalid_argument("buffer \"" + buffer.name() + "\" was not created with a TEXEL_BUFFER usage");
  }
  const VkDeviceSize bytes = range == VK_WHOLE_SIZE ? buffer.size() - offset : range;
  RequireTexelBufferElements(context, bytes / texel_bytes, "buffer \"" + buffer.name() + "\"");
  VkBufferViewCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO;
  info.buffer = buffer.handle();
  info.format = format;
  info.offset = offset;
  info.range = bytes / texel_bytes * texel_bytes;
  VkBufferView view = VK_NULL_HANDLE;
  Check(vkCreateBufferView(context.device(), &info, nullptr, &view), "vkCreateBufferView");
  view_ = UniqueBufferView(context.device(), view);
}

OutputTexels MakeOutputTexels(Context& context, uint64_t words, const std::string& name) {
  OutputTexels t;
  t.buffer = Buffer(context, {.size = words * 4, .usage = VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                              .memory = MemoryUsage::DeviceLocal, .name = name});
  t.view = BufferView(context, t.buffer, VK_FORMAT_R32_UINT, 4);
  return t;
}

std::optional<OutputTexels> ImportOutputTexels(Context& context, std::span<std::byte> into, uint64_t words, const std::string& name) {
  const VkDeviceSize a = context.host_import_alignment();
  if (a == 0 || into.empty() || into.size() < words * 4) return std::nullopt;
  const uintptr_t p = reinterpret_cast<uintptr_t>(into.data());
  const uintptr_t begin = p / a * a, end = AlignUp(uint64_t(p) + words * 4, a);
  const VkDeviceSize offset = p - begin;
  if (offset % std::max<VkDeviceSize>(1, context.limits().minTexelBufferOffsetAlignment) != 0) return std::nullopt;
  std::optional<Buffer> buffer =
      Buffer::ImportHost(context, reinterpret_cast<void*>(begin), end - begin, VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT, name);
  if (!buffer) return std::nullopt;
  OutputTexels t;
  t.buffer = std::move(*buffer);
  t.view = BufferView(context, t.buffer, VK_FORMAT_R32_UINT, 4, offset, words * 4);
  return t;
}

void RequireTexelBufferElements(const Context& context, uint64_t texels, std::string_view what) {
  const uint64_t limit = context.limits().maxTexelBufferElements;
  if (texels > limit) {
    throw std::runtime_error(std::string(what) + " needs " + std::to_string(texels) +
                             " texels of a texel buffer, more than this device's maxTexelBufferElements (" +
                             std::to_string(limit) + ")");
  }
}

UniformBlocks UploadUniformBlocks(Context& context, std::span<const std::byte> blocks, size_t block_size,
                                  std::string name) {
  if (block_size == 0 || blocks.size() % block_size != 0)
    throw std::invalid_argument("uniform blocks \"" + name + "\": " + std::to_string(blocks.size()) +
                                " bytes are not a whole number of " + std::to_string(block_size) + "-byte blocks");
  const VkDeviceSize align = std::max<VkDeviceSize>(context.limits().minUniformBufferOffsetAlignment, 16);
  const size_t count = blocks.size() / block_size;
  UniformBlocks u;
  u.stride = (block_size + align - 1) / align * align;
  std::vector<std::byte> bytes(u.stride * std::max<size_t>(count, 1));
  for (size_t i = 0; i < count; ++i) std::memcpy(bytes.data() + i * u.stride, blocks.data() + i * block_size, block_size);
  u.buffer = Buffer(context, {.size = bytes.size(), .usage = VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                              .memory = MemoryUsage::DeviceLocal, .name = std::move(name)});
  UploadToBuffer(context, u.buffer, bytes);
  return u;
}

}  // namespace vircam::gpu
