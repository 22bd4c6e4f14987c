#include "pipeline/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::pipeline {
namespace {

int bucket_of(double us) {
  if (us <= 1.0) return 0;
  const int b = static_cast<int>(std::log10(us) * LatencyHistogram::kBucketsPerDecade);
  return std::clamp(b, 0, LatencyHistogram::kBuckets - 1);
}

// Geometric centre of a bucket, in microseconds.
double bucket_centre(int b) {
  return std::pow(10.0, (b + 0.5) / LatencyHistogram::kBucketsPerDecade);
}

}  // namespace

void LatencyHistogram::record(double us) {
  buckets_[static_cast<std::size_t>(bucket_of(us))].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  const auto ns = static_cast<std::uint64_t>(std::max(0.0, us) * 1000.0);
  total_ns_.fetch_add(ns, std::memory_order_relaxed);
  std::uint64_t prev = max_ns_.load(std::memory_order_relaxed);
  while (ns > prev && !max_ns_.compare_exchange_weak(prev, ns, std::memory_order_relaxed)) {
  }
}

LatencySummary LatencyHistogram::summary() const {
  LatencySummary s;
  std::array<std::uint64_t, kBuckets> counts{};
  for (int b = 0; b < kBuckets; ++b) {
    counts[static_cast<std::size_t>(b)] = buckets_[static_cast<std::size_t>(b)].load(std::memory_order_relaxed);
    s.count += counts[static_cast<std::size_t>(b)];
  }
  if (s.count == 0) return s;
  auto quantile = [&](double q) {
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(s.count)));
    std::uint64_t seen = 0;
    for (int b = 0; b < kBuckets; ++b) {
      seen += counts[static_cast<std::size_t>(b)];
      if (seen >= std::max<std::uint64_t>(rank, 1)) return bucket_centre(b);
    }
    return bucket_centre(kBuckets - 1);
  };
  s.max_us = static_cast<double>(max_ns_.load(std::memory_order_relaxed)) / 1000.0;
  s.median_us = std::min(quantile(0.5), s.max_us);
  s.p99_us = std::min(quantile(0.99), s.max_us);
  s.mean_us = static_cast<double>(total_ns_.load(std::memory_order_relaxed)) / 1000.0 /
              static_cast<double>(s.count);
  return s;
}

void LatencyHistogram::reset() {
  for (auto& b : buckets_) b.store(0, std::memory_order_relaxed);
  count_.store(0);
  total_ns_.store(0);
  max_ns_.store(0);
}

}  // namespace refmap::pipeline
