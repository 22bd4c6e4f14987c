// The 2D Pre-Filter's output (thesis section 6.1.2, Algorithm 9: G_out,{valid,mirror,affected};
// eq. 6.5: the masked scan tuple the Post-Filter stores). Fixed capacity, so it can live in a
// preallocated pool and be refilled per scan without allocating.
//
// Frame: the sensor frame of the LaserScan it came from (x forward, y left, metres).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "pipeline/laser_scan.hpp"
#include "pipeline/line_extraction.hpp"
#include "pipeline/line_fit.hpp"

namespace refmap::pipeline {

// Object type mask m_{*,i} of the thesis (eq. 6.2, 6.4).
enum class EchoLabel : std::uint8_t {
  kValid = 0,     // free of reflective influence: to mapping
  kSurface = 1,   // on a transparent / specular surface ("mirror" in Algorithm 9): to mapping
  kAffected = 2,  // behind such a surface: held back for the Post-Filter
  kInvalid = 3,   // removed by removeSparsePoints() (sparse / jumping edge)
};

constexpr const char* to_string(EchoLabel label) {
  switch (label) {
    case EchoLabel::kValid:
      return "valid";
    case EchoLabel::kSurface:
      return "surface";
    case EchoLabel::kAffected:
      return "affected";
    case EchoLabel::kInvalid:
      return "invalid";
  }
  return "unknown";
}

struct MaskedEcho {
  float range_m = 0.0f;
  float intensity = 0.0f;
  EchoLabel label = EchoLabel::kInvalid;
  std::uint8_t source_echo = 0;  // index of this echo in LaserScan::echoes[beam]
};

// One point handed on, with where it came from.
struct ScanPoint {
  float x_m = 0.0f;  // sensor frame
  float y_m = 0.0f;
  float intensity = 0.0f;
  std::uint16_t beam = 0;
  std::uint8_t echo = 0;  // rank in MaskedScan::echoes[beam] (0 = nearest)
  EchoLabel label = EchoLabel::kValid;
};

inline constexpr int kMaxScanPoints = kMaxBeams * kMaxEchoesPerBeam;

struct MaskedScan {
  // Copied from the LaserScan.
  std::uint64_t sequence = 0;
  std::int64_t host_time_ns = 0;
  std::uint64_t sensor_time_ms = 0;
  double beam_time_increment_s = 0.0;
  float angle_min_rad = 0.0f;
  float angle_increment_rad = 0.0f;
  int beam_count = 0;

  // Per beam the echoes inside [range_min, range_max], nearest first, each with its label.
  std::array<std::uint8_t, kMaxBeams> echo_count{};
  std::array<std::array<MaskedEcho, kMaxEchoesPerBeam>, kMaxBeams> echoes{};

  // Fitted object surfaces (sensor frame), strongest first.
  int object_count = 0;
  std::array<LineSegment, kMaxLineObjects> objects{};

  // Valid and surface points, in beam order: the input of mapping.
  int point_count = 0;
  std::array<ScanPoint, kMaxScanPoints> points{};

  // Affected points, in beam order: kept for the Post-Filter (issue 6), not mapped.
  int held_back_count = 0;
  std::array<ScanPoint, kMaxScanPoints> held_back{};

  float beam_angle(int beam) const {
    return angle_min_rad + static_cast<float>(beam) * angle_increment_rad;
  }
  std::span<const LineSegment> object_view() const {
    return {objects.data(), static_cast<std::size_t>(object_count)};
  }
  std::span<const ScanPoint> mapping_points() const {
    return {points.data(), static_cast<std::size_t>(point_count)};
  }
  std::span<const ScanPoint> affected_points() const {
    return {held_back.data(), static_cast<std::size_t>(held_back_count)};
  }
};

}  // namespace refmap::pipeline
