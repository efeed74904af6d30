#pragma once
// A cache of loaded things (localization's references: features, depth, pose) bounded in bytes,
// shared by threads, least recently used evicted first (docs/localization.md, "At scale").
//
// Get(key, load, size) returns the value, calling load() on a miss; threads that ask for a key
// whose load is under way wait for that one load. After a load the least recently used values are
// evicted while the values' sizes add up to more than the budget (the value just loaded is never
// evicted by its own load, so one value larger than the budget is still used). A value is held by
// shared_ptr: one evicted while a thread uses it lives until that thread lets go, so the memory in
// use is the budget plus the values the running threads hold. A load that throws is not cached:
// the exception reaches every thread waiting for it, and the next Get loads again.
#include <algorithm>
#include <cstddef>
#include <iterator>
#include <functional>
#include <future>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

namespace vircam {

struct CacheStats {
  size_t hits = 0, misses = 0, evictions = 0;
  size_t bytes = 0, peak_bytes = 0;  // sizes of the cached values, now and at most
  size_t entries = 0;
};

template <class V>
class LruCache {
 public:
  explicit LruCache(size_t budget_bytes) : budget_(budget_bytes) {}

  std::shared_ptr<const V> Get(const std::string& key, const std::function<std::shared_ptr<const V>()>& load,
                               const std::function<size_t(const V&)>& size) {
    std::unique_lock lock(mutex_);
    if (auto it = entries_.find(key); it != entries_.end()) {
      ++stats_.hits;
      lru_.splice(lru_.begin(), lru_, it->second.at);
      auto future = it->second.value;
      lock.unlock();
      return future.get();
    }
    ++stats_.misses;
    std::promise<std::shared_ptr<const V>> promise;
    lru_.push_front(key);
    entries_.emplace(key, Entry{promise.get_future().share(), lru_.begin(), 0, false});
    lock.unlock();
    std::shared_ptr<const V> value;
    try {
      value = load();
    } catch (...) {
      lock.lock();
      Erase(key);
      lock.unlock();
      promise.set_exception(std::current_exception());
      throw;
    }
    promise.set_value(value);
    const size_t bytes = size(*value);
    lock.lock();
    Entry& e = entries_.at(key);
    e.bytes = bytes;
    e.ready = true;
    stats_.bytes += bytes;
    // Oldest first; values still loading (size unknown) and the one just loaded stay.
    for (auto it = std::prev(lru_.end()); stats_.bytes > budget_;) {
      const bool first = it == lru_.begin();
      auto prev = first ? it : std::prev(it);
      if (const std::string k = *it; k != key) {
        if (auto victim = entries_.find(k); victim->second.ready) {
          stats_.bytes -= victim->second.bytes;
          ++stats_.evictions;
          Erase(k);
        }
      }
      if (first) break;
      it = prev;
    }
    stats_.peak_bytes = std::max(stats_.peak_bytes, stats_.bytes);
    return value;
  }

  CacheStats stats() const {
    std::lock_guard lock(mutex_);
    CacheStats s = stats_;
    s.entries = entries_.size();
    return s;
  }
  size_t budget() const { return budget_; }

 private:
  struct Entry {
    std::shared_future<std::shared_ptr<const V>> value;
    typename std::list<std::string>::iterator at;
    size_t bytes;
    bool ready;
  };
  void Erase(const std::string& key) {
    auto it = entries_.find(key);
    lru_.erase(it->second.at);
    entries_.erase(it);
  }

  size_t budget_;
  mutable std::mutex mutex_;
  std::list<std::string> lru_;  // most recently used first
  std::unordered_map<std::string, Entry> entries_;
  CacheStats stats_;
};

}  // namespace vircam
