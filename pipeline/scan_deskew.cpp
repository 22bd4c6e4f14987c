#include "pipeline/scan_deskew.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::pipeline {

namespace {

constexpr double kStraight = 1e-9;  // rad: below this turn the arc is a straight line

// The twist that moves the sensor by `motion` (in its frame at the start) in dt_s: the inverse
// of integrate().
Twist2 twist_from(const slam::Pose2& motion, double dt_s) {
  const double theta = motion.yaw;
  Twist2 t;
  t.omega = theta / dt_s;
  if (std::abs(theta) < kStraight) {
    t.vx = motion.x / dt_s;
    t.vy = motion.y / dt_s;
    return t;
  }
  const double s = std::sin(theta), c1 = 1.0 - std::cos(theta);
  const double k = theta / (s * s + c1 * c1) / dt_s;
  t.vx = k * (s * motion.x + c1 * motion.y);
  t.vy = k * (-c1 * motion.x + s * motion.y);
  return t;
}

}  // namespace

slam::Pose2 integrate(const Twist2& twist, double dt_s) {
  const double theta = twist.omega * dt_s;
  if (std::abs(theta) < kStraight) return {twist.vx * dt_s, twist.vy * dt_s, theta};
  const double s = std::sin(theta), c1 = 1.0 - std::cos(theta);
  return {(twist.vx * s - twist.vy * c1) / twist.omega,
          (twist.vx * c1 + twist.vy * s) / twist.omega, slam::wrap_angle(theta)};
}

void deskew(MaskedScan& scan, const Twist2& twist) {
  const double dt = scan.beam_time_increment_s;
  if (!(dt > 0.0)) return;
  const auto at_beam = [&](int beam) { return integrate(twist, beam * dt); };
  const auto carry = [&](ScanPoint& p) {
    const Eigen::Vector2f q = at_beam(p.beam) * Eigen::Vector2f(p.x_m, p.y_m);
    p.x_m = q.x();
    p.y_m = q.y();
  };
  for (int i = 0; i < scan.point_count; ++i) carry(scan.points[static_cast<std::size_t>(i)]);
  for (int i = 0; i < scan.held_back_count; ++i) carry(scan.held_back[static_cast<std::size_t>(i)]);
  // An object spans a few degrees: it moves as a whole with the beam at its middle.
  const float increment = scan.angle_increment_rad;
  for (int i = 0; i < scan.object_count && increment != 0.0f; ++i) {
    LineSegment& o = scan.objects[static_cast<std::size_t>(i)];
    const Eigen::Vector2f mid = 0.5f * (o.first + o.last);
    const float bearing = std::atan2(mid.y(), mid.x());
    const int beam =
        std::clamp(static_cast<int>(std::lround((bearing - scan.angle_min_rad) / increment)), 0,
                   std::max(0, scan.beam_count - 1));
    const slam::Pose2 p = at_beam(beam);
    o.first = p * o.first;
    o.last = p * o.last;
    o.line.normal = slam::Pose2{0.0, 0.0, p.yaw} * o.line.normal;  // turned, not moved
    o.line.offset +=
        o.line.normal.dot(Eigen::Vector2f(static_cast<float>(p.x), static_cast<float>(p.y)));
  }
  scan.angle_increment_rad = static_cast<float>(increment + twist.omega * dt);
}

void MotionEstimate::observe(const slam::Pose2& world_from_sensor, std::uint64_t stamp_ms,
                             bool continuous) {
  constexpr int kSize = kBaselineScans + 1;
  if (!continuous || (count_ > 0 && stamp_ms <= ring_[(count_ - 1) % kSize].stamp_ms)) {
    reset();
    return;
  }
  ring_[count_ % kSize] = {world_from_sensor, stamp_ms};
  ++count_;
  if (count_ >= 2 * kSize) count_ -= kSize;  // bounded, same slots
  twist_.reset();
  if (count_ < kSize) return;
  const Stamped& oldest = ring_[count_ % kSize];
  const std::uint64_t span_ms = stamp_ms - oldest.stamp_ms;
  if (span_ms > kMaxBaselineMs) return;
  twist_ = twist_from(slam::between(oldest.pose, world_from_sensor),
                      static_cast<double>(span_ms) * 1e-3);
}

}  // namespace refmap::pipeline
