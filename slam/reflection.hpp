// Plane-mirror geometry in 2D (thesis section 6.1.3: the back-projection of points seen in a
// mirror; issue 6's map update). A mirror is the line through the segment a -> b; a beam that
// meets it within the segment is reflected and goes on, but the scanner reports the echo at the
// total path length along the original beam, behind the mirror: a phantom point.
//
// The reflection R across the line is an isometry with R(R(p)) = p. Since the reflected beam
// leaves the hit point m along R(d) and m = R(m), the phantom o + r d maps to R(o) + r R(d): the
// true point is the reflection of the phantom, and the beam looks as if it came from the
// virtual sensor R(o) (the sensor mirrored behind the line) along R(d), crossing the line at m.
//
// All positions in one frame (usually the world frame), metres; angles radians.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>

#include "slam/pose2.hpp"

namespace refmap::slam {

// Signed distance of p from the line through a -> b, positive on its left (counter-clockwise
// side). 0 for a degenerate segment (a == b).
float signed_distance(const Eigen::Vector2f& p, const Eigen::Vector2f& a, const Eigen::Vector2f& b);

// Reflection of a point across the line through a and b (a point on the line stays put; a
// degenerate segment returns p).
Eigen::Vector2f reflect_point(const Eigen::Vector2f& p, const Eigen::Vector2f& a,
                              const Eigen::Vector2f& b);

// Reflection of a direction (a free vector: no translation part).
Eigen::Vector2f reflect_direction(const Eigen::Vector2f& d, const Eigen::Vector2f& a,
                                  const Eigen::Vector2f& b);

// The virtual sensor pose: position reflected, heading reflected (yaw' = 2 phi - yaw, phi the
// line's direction). A reflection flips handedness, which a Pose2 cannot hold, so the sensor
// frame's y axis is flipped: reflect_point(pose * (x, y)) == reflect_pose(pose) * (x, -y), and a
// beam at angle alpha from the real sensor leaves the virtual one at angle -alpha.
Pose2 reflect_pose(const Pose2& pose, const Eigen::Vector2f& a, const Eigen::Vector2f& b);

// Where a beam meets a segment.
struct SegmentCrossing {
  float range = 0.0f;  // m from the beam's origin to the crossing
  float along = 0.0f;  // position on the segment: 0 at a, 1 at b
  Eigen::Vector2f point{0.0f, 0.0f};
};

// The crossing of the beam origin + t * direction (t in (0, max_range]) with the segment a-b
// lengthened by `margin` (m) at each end; nullopt when it misses, runs parallel or `direction`
// is zero (it need not be unit: range is in metres all the same).
std::optional<SegmentCrossing> beam_crossing(
    const Eigen::Vector2f& origin, const Eigen::Vector2f& direction, const Eigen::Vector2f& a,
    const Eigen::Vector2f& b, float max_range = std::numeric_limits<float>::infinity(),
    float margin = 0.0f);

// The crossing, if any, of the beam from the sensor at world_from_sensor to the sensor-frame
// end point p (before p: a beam that ends in front of the segment does not pass through it).
std::optional<SegmentCrossing> beam_crossing_to(const Pose2& world_from_sensor,
                                                const Eigen::Vector2f& p_sensor,
                                                const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                                                float margin = 0.0f);

// A phantom point put back where it really is.
struct BackProjection {
  Eigen::Vector2f true_point{0.0f, 0.0f};      // world: the reflection of the phantom
  Eigen::Vector2f mirror_point{0.0f, 0.0f};    // world: where the beam met the mirror
  Eigen::Vector2f direction{0.0f, 0.0f};       // unit: the reflected beam, mirror -> true point
  float range_to_mirror = 0.0f;                // m: sensor -> mirror
  float range_beyond = 0.0f;                   // m: mirror -> true point
  Eigen::Vector2f virtual_sensor{0.0f, 0.0f};  // world: the sensor reflected across the line
};

// Back-projection of the sensor-frame point p seen by the sensor at world_from_sensor through
// the mirror a-b: nullopt unless its beam crossed the mirror segment (lengthened by margin)
// before reaching p, i.e. unless p is a phantom of this mirror for this pose.
std::optional<BackProjection> back_project(const Pose2& world_from_sensor,
                                           const Eigen::Vector2f& p_sensor,
                                           const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                                           float margin = 0.0f);

// A mirror's segment a -> b (world frame, m).
struct MirrorSegment {
  Eigen::Vector2f a{0.0f, 0.0f};
  Eigen::Vector2f b{0.0f, 0.0f};
};

// A stretch of a reflected beam: from `origin` along the unit `direction` for `range` m.
struct BeamLeg {
  Eigen::Vector2f origin{0.0f, 0.0f};
  Eigen::Vector2f direction{1.0f, 0.0f};
  float range = 0.0f;
  int bounces = 0;  // mirrors of the list it met on the way (follow_reflections)
};

// Light bounces between mirrors that face each other: a beam reflected once may meet another
// mirror and be reflected again (images of images). Follows `leg` through every mirror of
// `mirrors` (lengthened by `margin` at each end) it meets first, reflecting it there with the
// range left, and returns the last leg: the one that ends at the true point. `leaving` indexes
// the mirror the leg starts on (-1: none); the mirror just left is not met again (a plane mirror
// cannot reflect a beam twice in a row). At most `max_bounces` reflections, a loop guard (the
// range ends it first in any real room).
BeamLeg follow_reflections(BeamLeg leg, std::span<const MirrorSegment> mirrors, float margin,
                           std::ptrdiff_t leaving = -1, int max_bounces = 16);

}  // namespace refmap::slam
