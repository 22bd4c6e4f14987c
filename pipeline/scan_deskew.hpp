// Motion compensation of a 2D scan (rolling shutter). The UTM-30LX sweeps its beams one after
// the other over 25 ms; a robot turning at 45 deg/s turns 0.84 deg in that time, so a beam at
// the end of the sweep points up to 0.6 deg away from where the scan's single pose says, 14 cm
// at 13 m. Each point is carried into the sensor frame at the time of beam 0 (the scan's stamp),
// assuming the sensor keeps the velocity of the last two scans (as KISS-ICP does).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "pipeline/masked_scan.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline {

// Sensor velocity in its own frame: m/s forward and left, rad/s counter-clockwise.
struct Twist2 {
  double vx = 0.0;
  double vy = 0.0;
  double omega = 0.0;
};

// The sensor pose `dt_s` after a time at which it moved with `twist`, relative to the pose at
// that time (the exact constant-velocity arc).
slam::Pose2 integrate(const Twist2& twist, double dt_s);

// Every point, held-back point and fitted object of `scan` carried into the sensor frame of
// beam 0. Beam b was measured b * beam_time_increment_s later. Echo ranges stay; the
// angle increment takes the turn, so beam_angle() still gives the deskewed bearing (the
// translation within one sweep, under 1 cm at 0.35 m/s, is left out of it).
void deskew(MaskedScan& scan, const Twist2& twist);

// Estimates the twist from the poses the SLAM stage gave to recent scans. A pose that was
// rejected or came from a relocalisation (a jump, not motion) starts the estimate anew.
//
// The velocity is taken over several scans, not the last two: a deskew error moves the next
// registered pose by up to the sweep's share of it, and that pose feeds the next velocity. Over
// two scans this loop gain (sweep / baseline, 19 / 25 ms for a UTM-30LX) is above 1/2 and the
// poses oscillate (measured: 1.7 deg from scan to scan); over kBaselineScans it is below 0.2.
class MotionEstimate {
 public:
  static constexpr int kBaselineScans = 4;

  // The pose of the scan taken at sensor time `stamp_ms`, and whether it is continuous with
  // the previous one (accepted by the local registration).
  void observe(const slam::Pose2& world_from_sensor, std::uint64_t stamp_ms, bool continuous);
  void reset() { count_ = 0, twist_.reset(); }
  // nullopt until kBaselineScans + 1 continuous poses are known.
  const std::optional<Twist2>& twist() const { return twist_; }

 private:
  struct Stamped {
    slam::Pose2 pose;
    std::uint64_t stamp_ms = 0;
  };
  // Poses further apart than this tell nothing about the motion within one sweep (the robot
  // may have stopped or turned between them).
  static constexpr std::uint64_t kMaxBaselineMs = 500;
  std::array<Stamped, kBaselineScans + 1> ring_{};
  int count_ = 0;  // poses in the ring; the newest at (count_ - 1) % size
  std::optional<Twist2> twist_;
};

}  // namespace refmap::pipeline
