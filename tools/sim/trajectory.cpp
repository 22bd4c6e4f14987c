#include "tools/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace refmap::sim {

Trajectory::Trajectory(std::vector<TimedPose> poses) : poses_(std::move(poses)) {}

Pose2 Trajectory::pose_at(double t_s) const {
  if (poses_.empty()) return {};
  if (t_s <= poses_.front().t) return poses_.front().pose;
  if (t_s >= poses_.back().t) return poses_.back().pose;
  // First pose with t > t_s; its predecessor has t <= t_s.
  const auto it = std::upper_bound(poses_.begin(), poses_.end(), t_s,
                                   [](double t, const TimedPose& p) { return t < p.t; });
  const TimedPose& b = *it;
  const TimedPose& a = *(it - 1);
  const double u = (t_s - a.t) / (b.t - a.t);
  const double dyaw = wrap_angle(b.pose.yaw - a.pose.yaw);
  return {a.pose.x + u * (b.pose.x - a.pose.x), a.pose.y + u * (b.pose.y - a.pose.y),
          wrap_angle(a.pose.yaw + u * dyaw)};
}

double Trajectory::duration() const { return poses_.empty() ? 0.0 : poses_.back().t; }

std::vector<TimedPose> time_waypoints(std::span<const Waypoint> waypoints, double speed_mps,
                                      double turn_rate_radps) {
  std::vector<TimedPose> out;
  out.reserve(waypoints.size());
  double t = 0.0;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (i > 0) {
      const Pose2& a = waypoints[i - 1].pose;
      const Pose2& b = waypoints[i].pose;
      const double dist = std::hypot(b.x - a.x, b.y - a.y);
      const double turn = std::abs(wrap_angle(b.yaw - a.yaw));
      const double dt = std::max(dist / speed_mps, turn / turn_rate_radps);
      if (dt <= 0.0) continue;  // a repeated waypoint adds nothing
      t += dt;
    }
    out.push_back({t, waypoints[i].pose});
  }
  return out;
}

}  // namespace refmap::sim
