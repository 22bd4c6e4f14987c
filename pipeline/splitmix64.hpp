// SplitMix64 (Steele, Lea, Flood: "Fast splittable pseudorandom number generators", 2014):
// a tiny, fully specified PRNG, so RANSAC draws are identical on every platform and standard
// library (std:: distributions are implementation-defined).
#pragma once

#include <cstdint>

namespace refmap::pipeline {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  // Uniform in [0, n) for 0 < n < 2^32: the top 32 bits scaled by n (bias < n / 2^32).
  std::uint32_t below(std::uint32_t n) {
    return static_cast<std::uint32_t>(((next() >> 32) * static_cast<std::uint64_t>(n)) >> 32);
  }

 private:
  std::uint64_t state_;
};

// Seed for one scan: results depend on (seed, sequence) only, never on earlier scans.
inline std::uint64_t scan_seed(std::uint64_t seed, std::uint64_t sequence) {
  return SplitMix64(seed ^ (sequence * 0xD1B54A32D192ED03ull)).next();
}

}  // namespace refmap::pipeline
