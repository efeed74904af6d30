// SelectDevice over made-up device lists: the default order, index and name choices, and the
// errors that list what there is.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "engine/gpu/context.h"

namespace vircam::gpu {
namespace {

DeviceInfo Device(uint32_t index, std::string name, VkPhysicalDeviceType type,
                  uint32_t api = VK_API_VERSION_1_3, bool compute = true) {
  DeviceInfo d;
  d.index = index;
  d.name = std::move(name);
  d.type = type;
  d.type_name = type == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU     ? "discrete"
                : type == VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU ? "integrated"
                : type == VK_PHYSICAL_DEVICE_TYPE_CPU            ? "cpu"
                                                                 : "other";
  d.api_version = api;
  d.has_compute_queue = compute;
  return d;
}

std::string ErrorOf(const std::vector<DeviceInfo>& devices, std::string_view request) {
  try {
    SelectDevice(devices, request, "--device");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

const std::vector<DeviceInfo> kMixed = {
    Device(0, "llvmpipe (LLVM 15.0.6, 256 bits)", VK_PHYSICAL_DEVICE_TYPE_CPU),
    Device(1, "Intel(R) UHD Graphics 630", VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU),
    Device(2, "NVIDIA GeForce RTX 3080", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU),
    Device(3, "NVIDIA GeForce RTX 4090", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU),
};

TEST(SelectDevice, DefaultPrefersDiscreteThenIntegratedThenCpu) {
  EXPECT_EQ(SelectDevice(kMixed, ""), 2u);
  EXPECT_EQ(SelectDevice(std::vector(kMixed.begin(), kMixed.begin() + 2), ""), 1u);
  EXPECT_EQ(SelectDevice(std::vector(kMixed.begin(), kMixed.begin() + 1), ""), 0u);
}

TEST(SelectDevice, DefaultSkipsDevicesThatCannotRunVircam) {
  const std::vector<DeviceInfo> devices = {
      Device(0, "old", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_1),
      Device(1, "graphics only", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_3, false),
      Device(2, "llvmpipe", VK_PHYSICAL_DEVICE_TYPE_CPU)};
  EXPECT_EQ(SelectDevice(devices, ""), 2u);
}

TEST(SelectDevice, ByIndex) {
  EXPECT_EQ(SelectDevice(kMixed, "0"), 0u);
  EXPECT_EQ(SelectDevice(kMixed, "3"), 3u);
}

TEST(SelectDevice, ByNameSubstringIgnoringCase) {
  EXPECT_EQ(SelectDevice(kMixed, "LLVMPIPE"), 0u);
  EXPECT_EQ(SelectDevice(kMixed, "uhd graphics"), 1u);
  EXPECT_EQ(SelectDevice(kMixed, "rtx 4090"), 3u);  // "4090" alone would be an index
  EXPECT_EQ(SelectDevice(kMixed, "nvidia"), 2u);  // the first match
}

TEST(SelectDevice, UnknownNameListsTheDevices) {
  const std::string message = ErrorOf(kMixed, "radeon");
  EXPECT_NE(message.find("--device \"radeon\" matches no Vulkan device"), std::string::npos)
      << message;
  for (const auto& d : kMixed) EXPECT_NE(message.find(d.name), std::string::npos) << message;
  EXPECT_NE(message.find("3: NVIDIA GeForce RTX 4090 (discrete, Vulkan 1.3.0)"), std::string::npos)
      << message;
}

TEST(SelectDevice, IndexOutOfRangeListsTheDevices) {
  const std::string message = ErrorOf(kMixed, "4");
  EXPECT_NE(message.find("no Vulkan device with that index"), std::string::npos) << message;
  EXPECT_NE(message.find("0: llvmpipe"), std::string::npos) << message;
  EXPECT_NE(ErrorOf(kMixed, "99999999999999999999").find("that index"), std::string::npos);
}

TEST(SelectDevice, ChosenDeviceThatCannotRunVircamSaysWhy) {
  const std::vector<DeviceInfo> devices = {
      Device(0, "old", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_1)};
  EXPECT_NE(ErrorOf(devices, "old").find("vircam needs 1.2"), std::string::npos);
  EXPECT_NE(ErrorOf(devices, "").find("no Vulkan device can run vircam"), std::string::npos);
  EXPECT_NE(ErrorOf({}, "").find("no Vulkan devices found"), std::string::npos);
}

TEST(ApiVersionString, MajorMinorPatch) {
  EXPECT_EQ(ApiVersionString(VK_MAKE_API_VERSION(0, 1, 3, 230)), "1.3.230");
}

}  // namespace
}  // namespace vircam::gpu
