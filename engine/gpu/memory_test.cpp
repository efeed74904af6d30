// Memory type choice over made-up memory layouts (discrete GPU, unified memory), and the size
// formatting used in limit errors.
#include "engine/gpu/memory.h"

#include <gtest/gtest.h>

namespace vircam::gpu {
namespace {

constexpr VkMemoryPropertyFlags kLocal = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
constexpr VkMemoryPropertyFlags kVisible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
constexpr VkMemoryPropertyFlags kCoherent = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
constexpr VkMemoryPropertyFlags kCached = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;

VkPhysicalDeviceMemoryProperties Types(std::initializer_list<VkMemoryPropertyFlags> flags) {
  VkPhysicalDeviceMemoryProperties p{};
  p.memoryHeapCount = 1;
  p.memoryHeaps[0].size = uint64_t{8} << 30;
  for (VkMemoryPropertyFlags f : flags) p.memoryTypes[p.memoryTypeCount++].propertyFlags = f;
  return p;
}

// A typical discrete GPU with resizable BAR: VRAM, system memory (write-combined and cached),
// and host-visible VRAM.
const VkPhysicalDeviceMemoryProperties kDiscrete =
    Types({kLocal, kVisible | kCoherent, kVisible | kCoherent | kCached,
           kLocal | kVisible | kCoherent});
// lavapipe and most integrated GPUs: one type that is everything.
const VkPhysicalDeviceMemoryProperties kUnified =
    Types({kLocal | kVisible | kCoherent | kCached});

TEST(ChooseMemoryType, DiscreteGpu) {
  EXPECT_EQ(ChooseMemoryType(kDiscrete, 0xF, MemoryUsage::DeviceLocal), 0u);  // not the BAR
  EXPECT_EQ(ChooseMemoryType(kDiscrete, 0xF, MemoryUsage::Upload), 1u);       // write-combined
  EXPECT_EQ(ChooseMemoryType(kDiscrete, 0xF, MemoryUsage::Readback), 2u);     // cached
}

TEST(ChooseMemoryType, UnifiedMemoryServesEverything) {
  for (auto usage : {MemoryUsage::DeviceLocal, MemoryUsage::Upload, MemoryUsage::Readback}) {
    EXPECT_EQ(ChooseMemoryType(kUnified, 0x1, usage), 0u);
  }
}

TEST(ChooseMemoryType, HonoursTypeBits) {
  EXPECT_EQ(ChooseMemoryType(kDiscrete, 0x8, MemoryUsage::DeviceLocal), 3u);
  EXPECT_EQ(ChooseMemoryType(kDiscrete, 0x1, MemoryUsage::Upload), std::nullopt);
  EXPECT_EQ(ChooseMemoryType(kDiscrete, 0x0, MemoryUsage::DeviceLocal), std::nullopt);
}

TEST(ChooseMemoryType, ReadbackFallsBackToUncachedAndUploadToNonCoherent) {
  const auto p = Types({kLocal, kVisible | kCoherent, kVisible | kCached});
  EXPECT_EQ(ChooseMemoryType(p, 0x2, MemoryUsage::Readback), 1u);
  EXPECT_EQ(ChooseMemoryType(p, 0x6, MemoryUsage::Upload), 1u);
  EXPECT_EQ(ChooseMemoryType(p, 0x4, MemoryUsage::Upload), 2u);  // needs flushes, but works
}

TEST(FormatMiB, ExactFractionalAndNearlyEqual) {
  EXPECT_EQ(FormatMiB(uint64_t{128} << 20), "128 MiB");
  EXPECT_EQ(FormatMiB(uint64_t{3} << 19), "1.50 MiB");
  EXPECT_EQ(FormatMiB((uint64_t{128} << 20) + 1), "128.00 MiB (134217729 bytes)");
}

TEST(AlignUp, PowersOfTwo) {
  EXPECT_EQ(AlignUp(0, 64), 0u);
  EXPECT_EQ(AlignUp(1, 64), 64u);
  EXPECT_EQ(AlignUp(64, 64), 64u);
  EXPECT_EQ(AlignUp(65, 16), 80u);
}

}  // namespace
}  // namespace vircam::gpu
