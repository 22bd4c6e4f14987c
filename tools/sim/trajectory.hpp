// The scanner's path through the world as timed poses, linearly interpolated in time (yaw along the
// shortest arc). Before the first pose and after the last the pose is held.
#pragma once

#include <span>
#include <vector>

#include "tools/sim/geometry.hpp"

namespace refmap::sim {

struct TimedPose {
  double t = 0.0;  // s, scene time
  Pose2 pose;      // world <- scanner
};

// A waypoint to drive to: position in m, yaw in rad (world frame).
struct Waypoint {
  Pose2 pose;
};

class Trajectory {
 public:
  Trajectory() = default;
  // Poses must have strictly increasing t (the scene loader checks this).
  explicit Trajectory(std::vector<TimedPose> poses);

  // Pose at scene time t_s (s); allocation free, O(log n).
  Pose2 pose_at(double t_s) const;
  // Time of the last pose (s); 0 for an empty or single-pose trajectory that starts at 0.
  double duration() const;
  std::span<const TimedPose> poses() const { return poses_; }

 private:
  std::vector<TimedPose> poses_;
};

// Times a waypoint list: the leg from waypoint i to i+1 takes
// max(distance / speed, |yaw change| / turn_rate), with x, y and yaw moving together.
// speed in m/s, turn_rate in rad/s, both > 0. The first waypoint is at t = 0.
std::vector<TimedPose> time_waypoints(std::span<const Waypoint> waypoints, double speed_mps,
                                      double turn_rate_radps);

}  // namespace refmap::sim
