#include "engine/gpu/pipeline.h"

#include <algorithm>
#include <stdexcept>

#include "engine/gpu/buffer.h"
#include "engine/gpu/check.h"
#include "engine/gpu/context.h"

namespace vircam::gpu {
namespace {

constexpr uint32_t kSpirvMagic = 0x07230203;

std::string Quoted(const std::string& name) { return "\"" + name + "\""; }

}  // namespace

ComputePipeline::ComputePipeline(Context& context, const ComputePipelineDesc& desc)
    : storage_buffers_(desc.storage_buffers),
      uniform_buffers_(desc.uniform_buffers),
      texel_buffers_(desc.texel_buffers),
      storage_texel_buffers_(desc.storage_texel_buffers),
      push_constant_bytes_(desc.push_constant_bytes),
      name_(desc.name) {
  const std::string what = "compute pipeline " + Quoted(name_);
  if (desc.spirv.size() < 5 || desc.spirv[0] != kSpirvMagic) {
    throw std::invalid_argument(what + ": the shader code is not SPIR-V");
  }
  if (push_constant_bytes_ % 4 != 0 ||
      push_constant_bytes_ > context.info().max_push_constants_size) {
    throw std::invalid_argument(what + ": " + std::to_string(push_constant_bytes_) +
                                " bytes of push constants; they must be a multiple of 4 and at "
                                "most this device's maxPushConstantsSize (" +
                                std::to_string(context.info().max_push_constants_size) + ")");
  }
  const uint32_t max_buffers = context.limits().maxPerStageDescriptorStorageBuffers;
  if (storage_buffers_ > max_buffers) {
    throw std::invalid_argument(what + ": " + std::to_string(storage_buffers_) +
                                " storage buffers; this device allows " +
                                std::to_string(max_buffers) + " per stage");
  }
  if (uniform_buffers_ > context.limits().maxPerStageDescriptorUniformBuffers) {
    throw std::invalid_argument(what + ": " + std::to_string(uniform_buffers_) +
                                " uniform buffers; this device allows " +
                                std::to_string(context.limits().maxPerStageDescriptorUniformBuffers) +
                                " per stage");
  }
  const VkDevice device = context.device();
  std::copy_n(context.limits().maxComputeWorkGroupCount, 3, max_group_count_);

  VkShaderModuleCreateInfo module_info{};
  module_info.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  module_info.codeSize = desc.spirv.size_bytes();
  module_info.pCode = desc.spirv.data();
  VkShaderModule module_handle = VK_NULL_HANDLE;
  Check(vkCreateShaderModule(device, &module_info, nullptr, &module_handle), "vkCreateShaderModule");
  const UniqueShaderModule module(device, module_handle);

  const uint32_t binding_count = this->binding_count();
  std::vector<VkDescriptorSetLayoutBinding> bindings(binding_count);
  for (uint32_t i = 0; i < binding_count; ++i) {
    bindings[i].binding = i;
    const uint32_t uniform_first = storage_buffers_, texel_first = uniform_first + uniform_buffers_,
                   storage_texel_first = texel_first + texel_buffers_;
    bindings[i].descriptorType = i < uniform_first         ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
                                 : i < texel_first         ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER
                                 : i < storage_texel_first ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER
                                                           : VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER;
    bindings[i].descriptorCount = 1;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  VkDescriptorSetLayoutCreateInfo set_info{};
  set_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  set_info.bindingCount = binding_count;
  set_info.pBindings = bindings.data();
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  Check(vkCreateDescriptorSetLayout(device, &set_info, nullptr, &set_layout),
        "vkCreateDescriptorSetLayout");
  set_layout_ = UniqueDescriptorSetLayout(device, set_layout);

  const VkPushConstantRange push_range{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_constant_bytes_};
  VkPipelineLayoutCreateInfo layout_info{};
  layout_info.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  layout_info.setLayoutCount = 1;
  layout_info.pSetLayouts = &set_layout;
  layout_info.pushConstantRangeCount = push_constant_bytes_ > 0 ? 1 : 0;
  layout_info.pPushConstantRanges = &push_range;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  Check(vkCreatePipelineLayout(device, &layout_info, nullptr, &layout), "vkCreatePipelineLayout");
  layout_ = UniquePipelineLayout(device, layout);

  std::vector<VkSpecializationMapEntry> entries;
  std::vector<uint32_t> values;
  for (const auto& [id, value] : desc.specialization) {
    entries.push_back({id, static_cast<uint32_t>(values.size() * sizeof(uint32_t)), sizeof(uint32_t)});
    values.push_back(value);
  }
  VkSpecializationInfo specialization{};
  specialization.mapEntryCount = static_cast<uint32_t>(entries.size());
  specialization.pMapEntries = entries.data();
  specialization.dataSize = values.size() * sizeof(uint32_t);
  specialization.pData = values.data();

  VkComputePipelineCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = module.get();
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = entries.empty() ? nullptr : &specialization;
  info.layout = layout;
  VkPipeline pipeline = VK_NULL_HANDLE;
  Check(vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline),
        "vkCreateComputePipelines");
  pipeline_ = UniquePipeline(device, pipeline);
  context.SetObjectName(VK_OBJECT_TYPE_PIPELINE, reinterpret_cast<uint64_t>(pipeline), name_);
}

DescriptorArena::DescriptorArena(Context& context, uint32_t sets_per_pool)
    : context_(&context), sets_per_pool_(std::max(sets_per_pool, 1u)) {}

void DescriptorArena::AddPool(const ComputePipeline& pipeline) {
  // Sized for sets of up to 8 storage and 2 uniform buffers on average; a pipeline with more gets
  // a pool that fits.
  const VkDescriptorPoolSize sizes[] = {
      {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, std::max(sets_per_pool_ * 8, pipeline.storage_buffers())},
      {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, std::max(sets_per_pool_ * 2, pipeline.uniform_buffers())},
      {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, std::max(sets_per_pool_ * 2, pipeline.texel_buffers())},
      {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, std::max(sets_per_pool_ * 2, pipeline.storage_texel_buffers())},
  };
  VkDescriptorPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  info.maxSets = sets_per_pool_;
  info.poolSizeCount = 4;
  info.pPoolSizes = sizes;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  Check(vkCreateDescriptorPool(context_->device(), &info, nullptr, &pool), "vkCreateDescriptorPool");
  pools_.emplace_back(context_->device(), pool);
}

DescriptorSet DescriptorArena::Allocate(const ComputePipeline& pipeline) {
  if (context_ == nullptr) throw std::logic_error("DescriptorArena used before construction");
  const VkDescriptorSetLayout layout = pipeline.set_layout();
  VkDescriptorSetAllocateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  info.descriptorSetCount = 1;
  info.pSetLayouts = &layout;
  DescriptorSet set;
  for (;; ++current_) {
    const bool fresh = current_ == pools_.size();
    if (fresh) AddPool(pipeline);
    info.descriptorPool = pools_[current_].get();
    const VkResult result = vkAllocateDescriptorSets(context_->device(), &info, &set.set_);
    if (result == VK_SUCCESS) break;
    // A full pool is expected; move on to the next. A fresh pool that fails is a real error.
    if (fresh || (result != VK_ERROR_OUT_OF_POOL_MEMORY && result != VK_ERROR_FRAGMENTED_POOL)) {
      Check(result, "vkAllocateDescriptorSets");
    }
  }
  set.device_ = context_->device();
  set.min_offset_alignment_ = context_->limits().minStorageBufferOffsetAlignment;
  set.max_range_ = context_->info().max_storage_buffer_range;
  set.pipeline_name_ = pipeline.name();
  set.storage_buffers_ = pipeline.storage_buffers();
  set.buffer_bindings_ = pipeline.storage_buffers() + pipeline.uniform_buffers();
  set.min_uniform_offset_alignment_ = context_->limits().minUniformBufferOffsetAlignment;
  set.max_uniform_range_ = context_->limits().maxUniformBufferRange;
  set.storage_texel_first_ = set.buffer_bindings_ + pipeline.texel_buffers();
  set.bound_.assign(pipeline.binding_count(), false);
  return set;
}

void DescriptorArena::Reset() {
  for (const auto& pool : pools_) {
    Check(vkResetDescriptorPool(context_->device(), pool.get(), 0), "vkResetDescriptorPool");
  }
  current_ = 0;
}

DescriptorSet& DescriptorSet::Bind(uint32_t binding, const Buffer& buffer, VkDeviceSize offset,
                                   VkDeviceSize range) {
  const std::string where = "binding " + std::to_string(binding) + " of pipeline " +
                            Quoted(pipeline_name_) + " (buffer " + Quoted(buffer.name()) + ")";
  if (set_ == VK_NULL_HANDLE) throw std::logic_error("DescriptorSet::Bind on an empty set");
  if (binding >= buffer_bindings_) {
    throw std::invalid_argument(where + ": the pipeline has " + std::to_string(buffer_bindings_) +
                                " buffer bindings (texel buffers bind a BufferView)");
  }
  const bool uniform = binding >= storage_buffers_;
  if (!uniform && !(buffer.usage() & VK_BUFFER_USAGE_STORAGE_BUFFER_BIT)) {
    throw std::invalid_argument(where + ": the buffer was not created with STORAGE_BUFFER usage");
  }
  if (uniform && !(buffer.usage() & VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT)) {
    throw std::invalid_argument(where + ": the buffer was not created with UNIFORM_BUFFER usage");
  }
  const VkDeviceSize alignment = uniform ? min_uniform_offset_alignment_ : min_offset_alignment_;
  if (offset % alignment != 0) {
    throw std::invalid_argument(where + ": offset " + std::to_string(offset) + " is not a multiple of min" +
                                (uniform ? "Uniform" : "Storage") + "BufferOffsetAlignment (" +
                                std::to_string(alignment) + ")");
  }
  if (offset >= buffer.size()) {
    throw std::out_of_range(where + ": offset " + std::to_string(offset) + " is past its end (" +
                            std::to_string(buffer.size()) + " bytes)");
  }
  const VkDeviceSize bytes = range == VK_WHOLE_SIZE ? buffer.size() - offset : range;
  if (bytes == 0 || bytes > buffer.size() - offset) {
    throw std::out_of_range(where + ": range of " + std::to_string(bytes) + " bytes at offset " +
                            std::to_string(offset) + " is outside the buffer (" +
                            std::to_string(buffer.size()) + " bytes)");
  }
  if (uniform && bytes > max_uniform_range_) {
    throw std::invalid_argument(where + ": " + std::to_string(bytes) + " bytes, more than this device's maxUniformBufferRange (" +
                                std::to_string(max_uniform_range_) + ")");
  }
  if (!uniform) RequireStorageRange(max_range_, bytes, where);
  const VkDescriptorBufferInfo info{buffer.handle(), offset, bytes};
  VkWriteDescriptorSet write{};
  write.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
  write.dstSet = set_;
  write.dstBinding = binding;
  write.descriptorCount = 1;
  write.descriptorType = uniform ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  write.pBufferInfo = &info;
  vkUpdateDescriptorSets(device_, 1, &write, 0, nullptr);
  bound_[binding] = true;
  return *this;
}

DescriptorSet& DescriptorSet::Bind(uint32_t binding, const BufferView& view) {
  if (set_ == VK_NULL_HANDLE) throw std::logic_error("DescriptorSet::Bind on an empty set");
  if (binding < buffer_bindings_ || binding >= bound_.size()) {
    throw std::invalid_argument("binding " + std::to_string(binding) + " of pipeline " + Quoted(pipeline_name_) +
                                " (view of " + Quoted(view.name()) + ") is not a texel buffer binding");
  }
  const VkBufferView handle = view.handle();
  VkWriteDescriptorSet write{};
  write.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
  write.dstSet = set_;
  write.dstBinding = binding;
  write.descriptorCount = 1;
  write.descriptorType = binding >= storage_texel_first_ ? VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER
                                                         : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
  write.pTexelBufferView = &handle;
  vkUpdateDescriptorSets(device_, 1, &write, 0, nullptr);
  bound_[binding] = true;
  return *this;
}

bool DescriptorSet::complete() const noexcept {
  return std::all_of(bound_.begin(), bound_.end(), [](bool b) { return b; });
}

void Dispatch(VkCommandBuffer cmd, const ComputePipeline& pipeline, VkDescriptorSet set,
              const void* push, uint32_t push_size, uint32_t gx, uint32_t gy, uint32_t gz) {
  const std::string what = "dispatch of " + Quoted(pipeline.name());
  if (push_size != pipeline.push_constant_bytes()) {
    throw std::invalid_argument(what + ": " + std::to_string(push_size) +
                                " bytes of push constants for a pipeline that takes " +
                                std::to_string(pipeline.push_constant_bytes()));
  }
  if (push_size > 0 && push == nullptr) throw std::invalid_argument(what + ": push is null");
  const uint32_t counts[3] = {gx, gy, gz};
  for (int i = 0; i < 3; ++i) {
    if (counts[i] > pipeline.max_group_count()[i]) {
      throw std::invalid_argument(
          what + ": " + std::to_string(counts[i]) + " workgroups in " + "xyz"[i] +
          ", more than this device's maxComputeWorkGroupCount (" +
          std::to_string(pipeline.max_group_count()[i]) + "); split the work");
    }
  }
  if (set == VK_NULL_HANDLE && pipeline.binding_count() > 0) {
    throw std::invalid_argument(what + ": no descriptor set for its buffers");
  }
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.handle());
  if (set != VK_NULL_HANDLE) {
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout(), 0, 1, &set, 0,
                            nullptr);
  }
  if (push_size > 0) {
    vkCmdPushConstants(cmd, pipeline.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, push_size, push);
  }
  vkCmdDispatch(cmd, gx, gy, gz);
}

void Dispatch(VkCommandBuffer cmd, const ComputePipeline& pipeline, const DescriptorSet& set,
              const void* push, uint32_t push_size, uint32_t gx, uint32_t gy, uint32_t gz) {
  if (!set.complete()) {
    throw std::invalid_argument("dispatch of " + Quoted(pipeline.name()) +
                                ": a buffer binding was never bound");
  }
  Dispatch(cmd, pipeline, set.handle(), push, push_size, gx, gy, gz);
}

void PipelineBarrier(VkCommandBuffer cmd, VkPipelineStageFlags src_stage, VkAccessFlags src_access,
                     VkPipelineStageFlags dst_stage, VkAccessFlags dst_access) {
  VkMemoryBarrier barrier{};
  barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  barrier.srcAccessMask = src_access;
  barrier.dstAccessMask = dst_access;
  vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

void ComputeToComputeBarrier(VkCommandBuffer cmd) {
  PipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                  VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                  VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
}

void ComputeToTransferBarrier(VkCommandBuffer cmd) {
  PipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                  VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
}

void ComputeToHostBarrier(VkCommandBuffer cmd) {
  PipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                  VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
}

void ComputeToDownloadBarrier(VkCommandBuffer cmd) {
  PipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                  VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                  VK_ACCESS_HOST_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT);
}

void DispatchPixelJobs(VkCommandBuffer cmd, std::span<const PixelJob> jobs, uint32_t tile_x, uint32_t tile_y) {
  for (const PixelJob& j : jobs) Dispatch(cmd, *j.pipeline, j.set, nullptr, 0, DivUp(j.width, tile_x), DivUp(j.height, tile_y), 1);
  ComputeToDownloadBarrier(cmd);
}

void TransferToComputeBarrier(VkCommandBuffer cmd) {
  PipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                  VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                  VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
}

}  // namespace vircam::gpu
