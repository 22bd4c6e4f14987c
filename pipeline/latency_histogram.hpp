// Per-stage latency histogram: written by one stage thread, read by anyone (status, benchmarks).
// Log-spaced buckets from 1 us to ~100 s (20 per decade) of relaxed atomics: recording costs a
// few nanoseconds, reading gives median / p99 / max within one bucket's width (~12 %).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace refmap::pipeline {

struct LatencySummary {
  std::uint64_t count = 0;
  double median_us = 0, p99_us = 0, max_us = 0, mean_us = 0;
};

class LatencyHistogram {
 public:
  static constexpr int kBucketsPerDecade = 20;
  static constexpr int kDecades = 8;
  static constexpr int kBuckets = kBucketsPerDecade * kDecades;

  void record(double microseconds);
  LatencySummary summary() const;
  void reset();

 private:
  std::array<std::atomic<std::uint64_t>, kBuckets> buckets_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> total_ns_{0};
  std::atomic<std::uint64_t> max_ns_{0};
};

}  // namespace refmap::pipeline
