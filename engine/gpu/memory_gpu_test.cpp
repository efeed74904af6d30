// The sub-allocator on the real device: placements never overlap and honour alignment, freed
// ranges merge and are reused, blocks are shared, and impossible sizes are refused clearly.
#include "engine/gpu/memory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "tests/support/gpu_fixture.h"

namespace vircam::gpu {
namespace {

class AllocatorTest : public vircam::testing::GpuTest {
 protected:
  // Requirements shaped like a buffer's, with the memory types a real buffer may use.
  VkMemoryRequirements Requirements(VkDeviceSize size, VkDeviceSize alignment) {
    if (type_bits_ == 0) {
      VkBufferCreateInfo info{};
      info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
      info.size = 256;
      info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
      VkBuffer buffer = VK_NULL_HANDLE;
      EXPECT_EQ(vkCreateBuffer(ctx().device(), &info, nullptr, &buffer), VK_SUCCESS);
      VkMemoryRequirements r{};
      vkGetBufferMemoryRequirements(ctx().device(), buffer, &r);
      vkDestroyBuffer(ctx().device(), buffer, nullptr);
      type_bits_ = r.memoryTypeBits;
    }
    return {size, alignment, type_bits_};
  }

  uint32_t type_bits_ = 0;
};

struct Placed {
  VkDeviceMemory memory;
  VkDeviceSize begin, end;
};

TEST_F(AllocatorTest, ManyAllocationsDoNotOverlapAndAreAligned) {
  // A private allocator with small blocks, so several blocks and block-sized requests occur.
  Allocator allocator(ctx().physical_device(), ctx().device(), {.block_size = 1 << 20});
  std::mt19937 rng(7);
  std::vector<MemoryAllocation> live;
  for (int i = 0; i < 400; ++i) {
    const VkDeviceSize alignment = VkDeviceSize{1} << (rng() % 13);  // 1 B .. 4 KiB
    const VkDeviceSize size = 1 + rng() % (i % 50 == 0 ? (3 << 20) : 20000);
    live.push_back(allocator.Allocate({.requirements = Requirements(size, alignment),
                                       .usage = MemoryUsage::DeviceLocal,
                                       .name = "random"}));
    const MemoryAllocation& a = live.back();
    ASSERT_EQ(a.offset() % alignment, 0u) << "allocation " << i;
    ASSERT_GE(a.size(), size);
    // Free a random earlier one now and then, so later placements reuse holes.
    if (rng() % 3 == 0) live.erase(live.begin() + rng() % live.size());
  }
  std::vector<Placed> ranges;
  for (const auto& a : live) ranges.push_back({a.memory(), a.offset(), a.offset() + a.size()});
  std::sort(ranges.begin(), ranges.end(), [](const Placed& x, const Placed& y) {
    return x.memory != y.memory ? x.memory < y.memory : x.begin < y.begin;
  });
  for (size_t i = 1; i < ranges.size(); ++i) {
    if (ranges[i].memory == ranges[i - 1].memory) {
      ASSERT_LE(ranges[i - 1].end, ranges[i].begin) << "overlapping allocations";
    }
  }
  const AllocatorStats stats = allocator.stats();
  EXPECT_EQ(stats.allocation_count, live.size());
  EXPECT_GT(stats.block_count, 1u);
  live.clear();
  // Everything merged back: only kept blocks remain, each one free range.
  const AllocatorStats after = allocator.stats();
  EXPECT_EQ(after.allocation_count, 0u);
  EXPECT_EQ(after.allocated_bytes, 0u);
  EXPECT_EQ(after.free_range_count, after.block_count);
  EXPECT_LE(after.block_count, 1u);
}

TEST_F(AllocatorTest, FreedRangesMergeAndAreReused) {
  Allocator allocator(ctx().physical_device(), ctx().device(), {.block_size = 1 << 20});
  auto allocate = [&](VkDeviceSize size) {
    return allocator.Allocate({.requirements = Requirements(size, 256), .name = "merge"});
  };
  MemoryAllocation a = allocate(1024);
  MemoryAllocation b = allocate(1024);
  MemoryAllocation c = allocate(1024);
  EXPECT_EQ(a.memory(), b.memory());  // sub-allocated from one block
  EXPECT_EQ(b.offset(), a.offset() + 1024);
  EXPECT_EQ(c.offset(), b.offset() + 1024);
  const VkDeviceSize a_offset = a.offset();
  EXPECT_EQ(allocator.stats().free_range_count, 1u);  // the tail
  b = MemoryAllocation();
  EXPECT_EQ(allocator.stats().free_range_count, 2u);  // the hole and the tail
  a = MemoryAllocation();
  EXPECT_EQ(allocator.stats().free_range_count, 2u);  // a + b merged into one hole
  // The merged hole of 2048 bytes takes a request that neither hole alone could.
  MemoryAllocation d = allocate(2048);
  EXPECT_EQ(d.offset(), a_offset);
  EXPECT_EQ(allocator.stats().free_range_count, 1u);
  d = MemoryAllocation();
  c = MemoryAllocation();
  const AllocatorStats stats = allocator.stats();
  EXPECT_EQ(stats.free_range_count, 1u);
  EXPECT_EQ(stats.block_count, 1u);  // the sole block is kept for the next request
  EXPECT_EQ(stats.allocated_bytes, 0u);
}

TEST_F(AllocatorTest, LargeRequestsGetTheirOwnBlockWhichIsFreedWithThem) {
  Allocator allocator(ctx().physical_device(), ctx().device(), {.block_size = 1 << 20});
  MemoryAllocation small = allocator.Allocate({.requirements = Requirements(4096, 64), .name = "s"});
  {
    MemoryAllocation big =
        allocator.Allocate({.requirements = Requirements(5 << 20, 64), .name = "big"});
    EXPECT_NE(big.memory(), small.memory());
    EXPECT_EQ(allocator.stats().block_count, 2u);
    EXPECT_EQ(allocator.stats().block_bytes, (1u << 20) + (5u << 20));
  }
  EXPECT_EQ(allocator.stats().block_count, 1u);
}

TEST_F(AllocatorTest, MoreThanMaxMemoryAllocationSizeIsRefusedWithSizes) {
  const VkDeviceSize limit = ctx().info().max_memory_allocation_size;
  try {
    ctx().allocator().Allocate({.requirements = Requirements(limit + (1 << 20), 64),
                                .name = "huge mesh"});
    FAIL() << "an allocation over maxMemoryAllocationSize was accepted";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("\"huge mesh\" needs " + FormatMiB(limit + (1 << 20))),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("maxMemoryAllocationSize (" + FormatMiB(limit) + ")"),
              std::string::npos)
        << message;
  }
}

TEST_F(AllocatorTest, HostVisibleMemoryIsMappedAtTheAllocationsOffset) {
  MemoryAllocation a = ctx().allocator().Allocate(
      {.requirements = Requirements(100, 64), .usage = MemoryUsage::Upload, .name = "a"});
  MemoryAllocation b = ctx().allocator().Allocate(
      {.requirements = Requirements(100, 64), .usage = MemoryUsage::Upload, .name = "b"});
  ASSERT_NE(a.mapped(), nullptr);
  ASSERT_NE(b.mapped(), nullptr);
  if (a.memory() == b.memory()) {
    EXPECT_EQ(static_cast<std::byte*>(b.mapped()) - static_cast<std::byte*>(a.mapped()),
              static_cast<std::ptrdiff_t>(b.offset() - a.offset()));
  }
  EXPECT_NO_THROW(a.Flush());  // no-ops in coherent memory, valid calls otherwise
  EXPECT_NO_THROW(b.Invalidate(10, 20));
}

TEST_F(AllocatorTest, ChosenTypesMatchTheirUse) {
  const auto& properties = ctx().allocator().memory_properties();
  const uint32_t bits = Requirements(64, 64).memoryTypeBits;
  const auto flags = [&](MemoryUsage usage) {
    return properties.memoryTypes[*ChooseMemoryType(properties, bits, usage)].propertyFlags;
  };
  EXPECT_TRUE(flags(MemoryUsage::DeviceLocal) & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  EXPECT_TRUE(flags(MemoryUsage::Upload) & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT);
  EXPECT_TRUE(flags(MemoryUsage::Upload) & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
  EXPECT_TRUE(flags(MemoryUsage::Readback) & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT);
}

}  // namespace
}  // namespace vircam::gpu
