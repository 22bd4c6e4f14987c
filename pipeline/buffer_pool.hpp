// A fixed pool of preallocated objects handed between stages by pointer, so the per-scan path
// never allocates. Any thread may acquire or release (Boost.Lockfree MPMC queue of free slots).
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include <boost/lockfree/queue.hpp>

namespace refmap::pipeline {

template <typename T>
class BufferPool {
 public:
  explicit BufferPool(std::size_t size) : storage_(size), free_(size) {
    for (auto& slot : storage_) {
      slot = std::make_unique<T>();
      free_.push(slot.get());
    }
  }
  BufferPool(const BufferPool&) = delete;
  BufferPool& operator=(const BufferPool&) = delete;

  // nullptr when every buffer is in flight (the caller decides: wait, or drop and count).
  T* acquire() {
    T* item = nullptr;
    return free_.pop(item) ? item : nullptr;
  }
  void release(T* item) {
    if (item) free_.push(item);
  }
  std::size_t size() const { return storage_.size(); }

 private:
  std::vector<std::unique_ptr<T>> storage_;
  boost::lockfree::queue<T*, boost::lockfree::fixed_sized<true>> free_;
};

}  // namespace refmap::pipeline
