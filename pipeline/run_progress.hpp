// How far a long computation is (issue 17: the final Post-Filter runs), written by the thread
// doing it and read by any other (a watch that logs it). Relaxed atomics, no locks: a reading may
// mix two neighbouring steps, which is harmless for a progress report.
#pragma once

#include <atomic>
#include <cstdint>

namespace refmap::pipeline {

class RunProgress {
 public:
  struct Reading {
    const char* step = nullptr;         // what the run does now; nullptr: no run in progress
    const char* unit = "";              // of done / total, e.g. "scans"
    std::uint64_t done = 0, total = 0;  // total 0: not known
  };

  // `step` and `unit`: string literals (they are kept as pointers).
  void begin(const char* step, const char* unit, std::uint64_t total) {
    total_.store(total, std::memory_order_relaxed);
    done_.store(0, std::memory_order_relaxed);
    unit_.store(unit, std::memory_order_relaxed);
    step_.store(step, std::memory_order_release);
  }
  void advance(std::uint64_t n = 1) { done_.fetch_add(n, std::memory_order_relaxed); }
  void end() { step_.store(nullptr, std::memory_order_release); }
  Reading read() const {
    Reading r;
    r.step = step_.load(std::memory_order_acquire);
    r.unit = unit_.load(std::memory_order_relaxed);
    r.done = done_.load(std::memory_order_relaxed);
    r.total = total_.load(std::memory_order_relaxed);
    return r;
  }

 private:
  std::atomic<const char*> step_{nullptr}, unit_{""};
  std::atomic<std::uint64_t> done_{0}, total_{0};
};

}  // namespace refmap::pipeline
