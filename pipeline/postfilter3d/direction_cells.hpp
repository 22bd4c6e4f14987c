// The 2 deg direction cells of prefilter3d::ViewedDirections (azimuth x elevation from a sensor
// position), as one bit each: what the history keeps per sweep to tell a direction the sweep
// never saw (the rig's blind cone, beyond the field of view) from one it saw.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace refmap::pipeline::postfilter3d {

class DirectionCells {
 public:
  static constexpr int kAzimuthCells = 180, kElevationCells = 90;
  static constexpr std::size_t kBytes = (kAzimuthCells * kElevationCells + 7) / 8;

  static int cell(const Eigen::Vector3f& sensor, const Eigen::Vector3f& point) {
    constexpr float kPi = 3.14159265f;
    const Eigen::Vector3f d = point - sensor;
    const float azimuth = std::atan2(d.y(), d.x());
    const float elevation = std::atan2(d.z(), std::hypot(d.x(), d.y()));
    const int a = std::clamp(static_cast<int>((azimuth + kPi) / (2.0f * kPi) * kAzimuthCells), 0, kAzimuthCells - 1);
    const int e = std::clamp(static_cast<int>((elevation + 0.5f * kPi) / kPi * kElevationCells), 0, kElevationCells - 1);
    return e * kAzimuthCells + a;
  }
  static void set(std::vector<std::uint8_t>& bits, int c) {
    bits[static_cast<std::size_t>(c) / 8] |= static_cast<std::uint8_t>(1u << (c % 8));
  }
  static bool get(std::span<const std::uint8_t> bits, int c) {
    return (bits[static_cast<std::size_t>(c) / 8] >> (c % 8)) & 1u;
  }
  // The direction of `point` from `sensor`, or a neighbouring one, has a bit set.
  static bool seen(std::span<const std::uint8_t> bits, const Eigen::Vector3f& sensor, const Eigen::Vector3f& point) {
    if (bits.size() < kBytes) return false;
    const int c = cell(sensor, point);
    const int a = c % kAzimuthCells, e = c / kAzimuthCells;
    for (int de = -1; de <= 1; ++de) {
      const int row = e + de;
      if (row < 0 || row >= kElevationCells) continue;
      for (int da = -1; da <= 1; ++da) {
        if (get(bits, row * kAzimuthCells + (a + da + kAzimuthCells) % kAzimuthCells)) return true;
      }
    }
    return false;
  }
};

}  // namespace refmap::pipeline::postfilter3d
