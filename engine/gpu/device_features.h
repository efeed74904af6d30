#pragma once
// The optional device features vircam knows (no Vulkan headers: gpu.h's adopt path takes them too).
namespace vircam::gpu {

// Optional device features that vircam enables when the device has them; kernels that need one
// check it here (an adopted device reports what the host says it enabled).
struct DeviceFeatures {
  bool shader_int16 = false;
  bool shader_int64 = false;
  bool shader_float64 = false;
  bool shader_int8 = false;
  bool shader_float16 = false;
  bool storage_buffer_8bit = false;   // storageBuffer8BitAccess
  bool storage_buffer_16bit = false;  // storageBuffer16BitAccess
  bool scalar_block_layout = false;
  bool timeline_semaphore = false;
};

}  // namespace vircam::gpu
