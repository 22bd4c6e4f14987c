#include "slam/reflection.hpp"

#include <cmath>

namespace refmap::slam {

namespace {

// Unit normal of the line a -> b (to its left); zero for a degenerate segment.
Eigen::Vector2f unit_normal(const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  const Eigen::Vector2f ab = b - a;
  const float length = ab.norm();
  if (!(length > 1e-9f)) return Eigen::Vector2f::Zero();
  return Eigen::Vector2f(-ab.y(), ab.x()) / length;
}

}  // namespace

float signed_distance(const Eigen::Vector2f& p, const Eigen::Vector2f& a,
                      const Eigen::Vector2f& b) {
  return unit_normal(a, b).dot(p - a);
}

Eigen::Vector2f reflect_point(const Eigen::Vector2f& p, const Eigen::Vector2f& a,
                              const Eigen::Vector2f& b) {
  const Eigen::Vector2f n = unit_normal(a, b);
  return p - 2.0f * n.dot(p - a) * n;
}

Eigen::Vector2f reflect_direction(const Eigen::Vector2f& d, const Eigen::Vector2f& a,
                                  const Eigen::Vector2f& b) {
  const Eigen::Vector2f n = unit_normal(a, b);
  return d - 2.0f * n.dot(d) * n;
}

Pose2 reflect_pose(const Pose2& pose, const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  const Eigen::Vector2f ab = b - a;
  if (!(ab.norm() > 1e-9f)) return pose;
  // In double: the yaw of a pose is kept to double precision elsewhere too.
  const Eigen::Vector2d ad = a.cast<double>(), abd = ab.cast<double>();
  const Eigen::Vector2d n = Eigen::Vector2d(-abd.y(), abd.x()).normalized();
  const Eigen::Vector2d o(pose.x, pose.y);
  const Eigen::Vector2d r = o - 2.0 * n.dot(o - ad) * n;
  const double phi = std::atan2(abd.y(), abd.x());
  return {r.x(), r.y(), wrap_angle(2.0 * phi - pose.yaw)};
}

std::optional<SegmentCrossing> beam_crossing(const Eigen::Vector2f& origin,
                                             const Eigen::Vector2f& direction,
                                             const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                                             float max_range, float margin) {
  const float dir_len = direction.norm();
  const Eigen::Vector2f ab = b - a;
  const float length = ab.norm();
  if (!(dir_len > 1e-9f) || !(length > 1e-9f)) return std::nullopt;
  const Eigen::Vector2f d = direction / dir_len;
  const Eigen::Vector2f u = ab / length;
  // origin + t d = a + s u, solved by Cramer's rule.
  const float den = d.x() * u.y() - d.y() * u.x();
  if (std::abs(den) < 1e-9f) return std::nullopt;
  const Eigen::Vector2f w = a - origin;
  const float t = (w.x() * u.y() - w.y() * u.x()) / den;
  const float s = (w.x() * d.y() - w.y() * d.x()) / den;
  if (!(t > 0.0f) || t > max_range || s < -margin || s > length + margin) return std::nullopt;
  return SegmentCrossing{t, s / length, origin + t * d};
}

std::optional<SegmentCrossing> beam_crossing_to(const Pose2& world_from_sensor,
                                                const Eigen::Vector2f& p_sensor,
                                                const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                                                float margin) {
  const Eigen::Vector2f o = world_from_sensor * Eigen::Vector2f::Zero();
  const Eigen::Vector2f p = world_from_sensor * p_sensor;
  return beam_crossing(o, p - o, a, b, (p - o).norm(), margin);
}

std::optional<BackProjection> back_project(const Pose2& world_from_sensor,
                                           const Eigen::Vector2f& p_sensor,
                                           const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                                           float margin) {
  const auto hit = beam_crossing_to(world_from_sensor, p_sensor, a, b, margin);
  if (!hit) return std::nullopt;
  const Eigen::Vector2f o = world_from_sensor * Eigen::Vector2f::Zero();
  const Eigen::Vector2f phantom = world_from_sensor * p_sensor;
  const float range = (phantom - o).norm();
  BackProjection bp;
  bp.true_point = reflect_point(phantom, a, b);
  bp.mirror_point = hit->point;
  bp.direction = reflect_direction((phantom - o) / range, a, b);
  bp.range_to_mirror = hit->range;
  bp.range_beyond = range - hit->range;
  bp.virtual_sensor = reflect_point(o, a, b);
  return bp;
}

BeamLeg follow_reflections(BeamLeg leg, std::span<const MirrorSegment> mirrors, float margin,
                           std::ptrdiff_t leaving, int max_bounces) {
  std::ptrdiff_t left = leaving;  // the mirror the leg starts on
  while (leg.bounces < max_bounces) {
    std::optional<SegmentCrossing> first;
    std::ptrdiff_t met = -1;
    for (std::size_t i = 0; i < mirrors.size(); ++i) {
      if (static_cast<std::ptrdiff_t>(i) == left) continue;
      const auto hit =
          beam_crossing(leg.origin, leg.direction, mirrors[i].a, mirrors[i].b, leg.range, margin);
      if (hit && hit->range < leg.range && (!first || hit->range < first->range)) {
        first = hit;
        met = static_cast<std::ptrdiff_t>(i);
      }
    }
    if (!first) break;
    const MirrorSegment& m = mirrors[static_cast<std::size_t>(met)];
    leg.origin = first->point;
    leg.direction = reflect_direction(leg.direction, m.a, m.b);
    leg.range -= first->range;
    ++leg.bounces;
    left = met;
  }
  return leg;
}

}  // namespace refmap::slam
