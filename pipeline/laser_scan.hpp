// A 2D multi-echo laser scan in the sensor frame, as it travels through the pipeline.
// Fixed capacity (the UTM-30LX-EW's 1081 beams, 3 echoes) so scans live in a preallocated pool
// and the per-scan path never allocates.
//
// Frame: sensor frame, x forward (step AFRT = 540), y left, angles counter-clockwise.
// Beam i points at angle_min_rad + i * angle_increment_rad.
#pragma once

#include <array>
#include <cstdint>

namespace refmap::pipeline {

inline constexpr int kMaxBeams = 1081;
inline constexpr int kMaxEchoesPerBeam = 3;

struct EchoReturn {
  float range_m = 0.0f;    // 0 for no return / error code
  float intensity = 0.0f;  // raw sensor units (0..2^18), 0 when not sent
};

struct LaserScan {
  std::uint64_t sequence = 0;        // position in the stream, for determinism checks
  std::int64_t host_time_ns = 0;     // host time of beam 0
  std::uint64_t sensor_time_ms = 0;  // unwrapped sensor stamp
  double beam_time_increment_s = 25e-3 / 1440.0;  // time between consecutive beams
  float angle_min_rad = 0.0f;
  float angle_increment_rad = 0.0f;
  int beam_count = 0;
  std::array<std::uint8_t, kMaxBeams> echo_count{};
  std::array<std::array<EchoReturn, kMaxEchoesPerBeam>, kMaxBeams> echoes{};

  float beam_angle(int beam) const {
    return angle_min_rad + static_cast<float>(beam) * angle_increment_rad;
  }
};

}  // namespace refmap::pipeline
