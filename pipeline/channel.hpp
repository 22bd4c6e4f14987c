// A bounded single-producer/single-consumer channel between two pipeline stages.
//
// The queue is Boost.Lockfree's spsc_queue (wait-free push/pop); the consumer sleeps on a C++20
// atomic wait (a futex on Linux) until the producer signals: no locks, no polling, no spinning.
//
// Overload policy, explicit and counted:
// - Backpressure (replay): push_wait() sleeps while the queue is full, so nothing is lost.
// - Drop oldest (live): push() never blocks; the consumer keeps at most `live_backlog` items
//   waiting and drops the oldest beyond that (pop_newest()). If the queue is full anyway (the
//   consumer is wedged) the newest item is refused and counted as `refused`.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>

#include <boost/lockfree/spsc_queue.hpp>

namespace refmap::pipeline {

template <typename T>
class Channel {
 public:
  explicit Channel(std::size_t capacity) : queue_(capacity), capacity_(capacity) {}

  // Producer side. Returns false (and counts) if the queue is full.
  bool push(const T& item) {
    if (!queue_.push(item)) {
      refused_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    signal(items_);
    return true;
  }

  // Producer side: waits while full. Returns false if the channel was closed meanwhile.
  bool push_wait(const T& item) {
    for (;;) {
      const std::uint32_t seen = space_.load(std::memory_order_acquire);
      if (queue_.push(item)) {
        signal(items_);
        return true;
      }
      if (closed_.load(std::memory_order_acquire)) return false;
      space_.wait(seen, std::memory_order_acquire);
    }
  }

  // Consumer side: sleeps until an item arrives; nullopt once closed and drained.
  std::optional<T> pop_wait() {
    for (;;) {
      const std::uint32_t seen = items_.load(std::memory_order_acquire);
      T item;
      if (queue_.pop(item)) {
        signal(space_);
        return item;
      }
      if (closed_.load(std::memory_order_acquire)) return std::nullopt;
      items_.wait(seen, std::memory_order_acquire);
    }
  }

  // Consumer side: an item if one is waiting, never sleeps.
  std::optional<T> try_pop() {
    T item;
    if (!queue_.pop(item)) return std::nullopt;
    signal(space_);
    return item;
  }

  // Consumer side, live mode: like pop_wait() but first drops the oldest items beyond
  // `backlog` waiting ones, handing each dropped item to `release` (e.g. back to its pool).
  template <typename Release>
  std::optional<T> pop_newest(std::size_t backlog, Release&& release) {
    T stale;
    while (queue_.read_available() > backlog + 1 && queue_.pop(stale)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      release(stale);
      signal(space_);
    }
    return pop_wait();
  }

  // Either side: wakes everyone; pop_wait() returns nullopt once the queue is empty.
  void close() {
    closed_.store(true, std::memory_order_release);
    signal(items_);
    signal(space_);
  }

  // Any thread: items pushed minus items taken, from the two signal counters (spsc_queue's own
  // read_available() is for the consumer only). Between a push and its signal it may lag by one.
  std::size_t depth() const {
    const auto d = static_cast<std::int32_t>(items_.load(std::memory_order_acquire) -
                                             space_.load(std::memory_order_acquire));
    return d > 0 ? static_cast<std::size_t>(d) : 0;
  }
  std::size_t capacity() const { return capacity_; }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t refused() const { return refused_.load(std::memory_order_relaxed); }
  bool closed() const { return closed_.load(std::memory_order_acquire); }

 private:
  static void signal(std::atomic<std::uint32_t>& counter) {
    counter.fetch_add(1, std::memory_order_release);
    counter.notify_all();
  }

  boost::lockfree::spsc_queue<T> queue_;
  std::size_t capacity_;
  std::atomic<std::uint32_t> items_{0};  // bumped on every push: the consumer waits on it
  std::atomic<std::uint32_t> space_{0};  // bumped on every pop: a blocked producer waits on it
  std::atomic<bool> closed_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> refused_{0};
};

}  // namespace refmap::pipeline
