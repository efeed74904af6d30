// Check() and ResultName(): the messages every Vulkan failure in vircam is reported with.
#include "engine/gpu/check.h"

#include <gtest/gtest.h>

#include <string>

namespace vircam::gpu {
namespace {

TEST(Check, SuccessDoesNotThrow) { EXPECT_NO_THROW(Check(VK_SUCCESS, "vkCreateBuffer")); }

TEST(Check, ErrorNamesTheCallAndTheResult) {
  try {
    Check(VK_ERROR_OUT_OF_DEVICE_MEMORY, "vkCreateBuffer");
    FAIL() << "Check did not throw";
  } catch (const VulkanError& e) {
    EXPECT_EQ(e.result(), VK_ERROR_OUT_OF_DEVICE_MEMORY);
    EXPECT_STREQ(e.what(), "vkCreateBuffer failed: VK_ERROR_OUT_OF_DEVICE_MEMORY");
  }
}

TEST(Check, StatusCodesThrowToo) {
  // A VK_INCOMPLETE where vircam expected everything means a list was cut short.
  EXPECT_THROW(Check(VK_INCOMPLETE, "vkEnumeratePhysicalDevices"), VulkanError);
}

TEST(Check, VulkanErrorIsARuntimeError) {
  EXPECT_THROW(Check(VK_ERROR_DEVICE_LOST, "vkQueueSubmit"), std::runtime_error);
}

TEST(ResultName, KnownAndUnknownCodes) {
  EXPECT_EQ(ResultName(VK_ERROR_DEVICE_LOST), "VK_ERROR_DEVICE_LOST");
  EXPECT_EQ(ResultName(VK_TIMEOUT), "VK_TIMEOUT");
  EXPECT_EQ(ResultName(static_cast<VkResult>(-12345)), "VkResult(-12345)");
}

}  // namespace
}  // namespace vircam::gpu
