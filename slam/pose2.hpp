// SE(2) pose as x, y (m) and yaw (rad). A Pose2 named `world_from_sensor` maps sensor-frame
// points into the world frame: p_world = pose * p_sensor.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>

namespace refmap::slam {

// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

struct Pose2 {
  double x = 0.0;    // m
  double y = 0.0;    // m
  double yaw = 0.0;  // rad

  Eigen::Vector2d translation() const { return {x, y}; }

  // (this * other): apply `other` first, then this.
  Pose2 operator*(const Pose2& o) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {x + c * o.x - s * o.y, y + s * o.x + c * o.y, wrap_angle(yaw + o.yaw)};
  }

  Pose2 inverse() const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {-(c * x + s * y), s * x - c * y, wrap_angle(-yaw)};
  }

  Eigen::Vector2f operator*(const Eigen::Vector2f& p) const {
    const float c = static_cast<float>(std::cos(yaw)), s = static_cast<float>(std::sin(yaw));
    return {static_cast<float>(x) + c * p.x() - s * p.y(),
            static_cast<float>(y) + s * p.x() + c * p.y()};
  }
};

// The motion from a to b, expressed in a's frame: a * between(a, b) == b.
inline Pose2 between(const Pose2& a, const Pose2& b) { return a.inverse() * b; }

}  // namespace refmap::slam
