// The robot's pose at a host time from the 2D pipeline's trajectory (one entry per scan it
// processed, the scanner's pose at the scan's first beam), interpolated between the entries
// around that time. Lock-free: the log is append-only and readable while the 2D pipeline writes.
#pragma once

#include <cstdint>
#include <optional>

#include "pipeline/sweep/sweep_assembler.hpp"
#include "pipeline/trajectory_log.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline {

class TrajectoryPoses final : public sweep::RobotPoseSource {
 public:
  // `sensor_in_robot`: where the 2D pipeline's scanner sits in the robot frame (its pose is
  // robot * sensor_in_robot).
  TrajectoryPoses(const TrajectoryLog& log, const slam::Pose2& sensor_in_robot)
      : log_(log), robot_from_sensor_(sensor_in_robot.inverse()) {}

  // Before the first entry: the first pose (the map starts there). After the newest: nullopt,
  // unless hold_newest() is set (the end of a stream: no later pose will come).
  std::optional<slam::Pose2> pose_at(std::int64_t host_time_ns) const override {
    const std::size_t n = log_.size();
    if (n == 0) return std::nullopt;
    const TrajectoryEntry& first = log_.at(0);
    if (host_time_ns <= first.host_time_ns) return robot(first.pose);
    const TrajectoryEntry& last = log_.at(n - 1);
    if (host_time_ns > last.host_time_ns) {
      if (hold_) return robot(last.pose);
      return std::nullopt;
    }
    // First entry at or after t (entries are in time order).
    std::size_t lo = 1, hi = n - 1;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (log_.at(mid).host_time_ns < host_time_ns) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    const TrajectoryEntry& b = log_.at(lo);
    const TrajectoryEntry& a = log_.at(lo - 1);
    const std::int64_t span = b.host_time_ns - a.host_time_ns;
    if (span <= 0) return robot(b.pose);
    const double f = static_cast<double>(host_time_ns - a.host_time_ns) / static_cast<double>(span);
    const slam::Pose2 pose{a.pose.x + f * (b.pose.x - a.pose.x), a.pose.y + f * (b.pose.y - a.pose.y),
                           slam::wrap_angle(a.pose.yaw + f * slam::wrap_angle(b.pose.yaw - a.pose.yaw))};
    return robot(pose);
  }

  // True once an entry at or after t exists.
  bool covers(std::int64_t host_time_ns) const {
    const std::size_t n = log_.size();
    return n > 0 && log_.at(n - 1).host_time_ns >= host_time_ns;
  }
  void hold_newest(bool hold) { hold_ = hold; }

 private:
  slam::Pose2 robot(const slam::Pose2& sensor) const { return sensor * robot_from_sensor_; }

  const TrajectoryLog& log_;
  slam::Pose2 robot_from_sensor_;
  bool hold_ = false;
};

}  // namespace refmap::pipeline
