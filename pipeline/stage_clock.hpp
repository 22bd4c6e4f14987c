// The clocks of a pipeline stage thread (Pipeline2d, Pipeline3d): its latency in microseconds,
// and its heartbeat for the service watchdog (stalled_for()): while a BusyMark lives, `since`
// holds when the stage started its current item; 0 when idle.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

namespace refmap::pipeline {

inline std::int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

inline double elapsed_us(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - since).count();
}

class BusyMark {
 public:
  explicit BusyMark(std::atomic<std::int64_t>& since) : since_(since) {
    since_.store(steady_now_ns(), std::memory_order_relaxed);
  }
  ~BusyMark() { since_.store(0, std::memory_order_relaxed); }
  BusyMark(const BusyMark&) = delete;
  BusyMark& operator=(const BusyMark&) = delete;

 private:
  std::atomic<std::int64_t>& since_;
};

}  // namespace refmap::pipeline
