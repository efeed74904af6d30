#pragma once
// Turns Vulkan result codes into exceptions: every Vulkan call in vircam goes through Check(), so
// a failure names the call and the result ("vkCreateBuffer failed: VK_ERROR_OUT_OF_DEVICE_MEMORY").
#include <vulkan/vulkan.h>

#include <stdexcept>
#include <string>

namespace vircam::gpu {

// A failed Vulkan call; result() is the VkResult it returned.
class VulkanError : public std::runtime_error {
 public:
  VulkanError(VkResult result, const std::string& message)
      : std::runtime_error(message), result_(result) {}
  VkResult result() const noexcept { return result_; }

 private:
  VkResult result_;
};

// "VK_ERROR_OUT_OF_DEVICE_MEMORY"; "VkResult(<n>)" for codes this build does not know.
std::string ResultName(VkResult result);

// Throws VulkanError("<call> failed: <result name>") unless result is VK_SUCCESS. Positive status
// codes (VK_INCOMPLETE, VK_TIMEOUT, VK_NOT_READY) throw too: vircam never expects them where it
// uses Check(), so getting one means something was cut short.
inline void Check(VkResult result, const char* call) {
  if (result != VK_SUCCESS) {
    throw VulkanError(result, std::string(call) + " failed: " + ResultName(result));
  }
}

}  // namespace vircam::gpu
