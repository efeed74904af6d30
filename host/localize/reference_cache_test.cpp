// LruCache (reference_cache.h): bounded bytes, least recently used evicted first, one load per key
// however many threads ask, failed loads not kept.
#include "host/localize/reference_cache.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace vircam {
namespace {

using Cache = LruCache<std::vector<char>>;

// A value of `bytes` bytes, counting the loads.
std::function<std::shared_ptr<const std::vector<char>>()> Loader(size_t bytes, int& loads) {
  return [bytes, &loads] {
    ++loads;
    return std::make_shared<const std::vector<char>>(bytes, 'x');
  };
}
size_t Size(const std::vector<char>& v) { return v.size(); }

TEST(LruCache, EvictsTheLeastRecentlyUsedBeyondTheBudget) {
  Cache cache(300);
  int loads = 0;
  cache.Get("a", Loader(100, loads), Size);
  cache.Get("b", Loader(100, loads), Size);
  cache.Get("c", Loader(100, loads), Size);
  EXPECT_EQ(cache.stats().bytes, 300u);
  cache.Get("a", Loader(100, loads), Size);  // a is now the most recent: b is the oldest
  EXPECT_EQ(loads, 3);
  cache.Get("d", Loader(100, loads), Size);  // 400 > 300: b goes
  EXPECT_EQ(loads, 4);
  const CacheStats s = cache.stats();
  EXPECT_EQ(s.evictions, 1u);
  EXPECT_EQ(s.bytes, 300u);
  EXPECT_EQ(s.peak_bytes, 300u);
  EXPECT_EQ(s.entries, 3u);
  EXPECT_EQ(s.hits, 1u);
  EXPECT_EQ(s.misses, 4u);
  cache.Get("a", Loader(100, loads), Size);
  cache.Get("c", Loader(100, loads), Size);
  cache.Get("d", Loader(100, loads), Size);
  EXPECT_EQ(loads, 4) << "a, c, d stayed";
  cache.Get("b", Loader(100, loads), Size);
  EXPECT_EQ(loads, 5) << "b was evicted";
}

TEST(LruCache, AValueLargerThanTheBudgetIsStillReturnedAndEvictsTheRest) {
  Cache cache(150);
  int loads = 0;
  cache.Get("a", Loader(100, loads), Size);
  const auto big = cache.Get("big", Loader(1000, loads), Size);
  EXPECT_EQ(big->size(), 1000u);
  const CacheStats s = cache.stats();
  EXPECT_EQ(s.entries, 1u);
  EXPECT_EQ(s.bytes, 1000u);
  EXPECT_EQ(s.evictions, 1u);
}

TEST(LruCache, ManyThreadsAskingForOneKeyLoadItOnce) {
  Cache cache(1 << 20);
  std::atomic<int> loads = 0;
  std::vector<std::thread> threads;
  std::vector<size_t> got(8);
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      got[t] = cache
                   .Get("k",
                        [&] {
                          ++loads;
                          std::this_thread::sleep_for(std::chrono::milliseconds(50));
                          return std::make_shared<const std::vector<char>>(7, 'x');
                        },
                        Size)
                   ->size();
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(loads, 1);
  for (size_t g : got) EXPECT_EQ(g, 7u);
  EXPECT_EQ(cache.stats().misses, 1u);
  EXPECT_EQ(cache.stats().hits, 7u);
}

TEST(LruCache, AFailedLoadIsNotKept) {
  Cache cache(1000);
  int loads = 0;
  EXPECT_THROW(cache.Get("a", [&]() -> std::shared_ptr<const std::vector<char>> {
    ++loads;
    throw std::runtime_error("no depth map");
  }, Size), std::runtime_error);
  EXPECT_EQ(cache.stats().entries, 0u);
  cache.Get("a", Loader(10, loads), Size);
  EXPECT_EQ(loads, 2);
  EXPECT_EQ(cache.stats().bytes, 10u);
}

}  // namespace
}  // namespace vircam
