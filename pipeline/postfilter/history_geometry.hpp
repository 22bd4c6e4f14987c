// Geometry of the Post-Filter's re-label (thesis Algorithm 11 lines 4-19, Figure 6.5, 6.8): an
// object fitted in the world frame, seen from the pose of the scan a point came from (not from
// the map origin), and the reflection of a point across an object's line.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "pipeline/line_fit.hpp"
#include "pipeline/sector.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline::postfilter {

// A history point behind an object (for the map update: erase / back-project / insert).
struct BehindPoint {
  Eigen::Vector2f world{0.0f, 0.0f};  // m, where the scanner reported it
  float intensity = 0.0f;
  slam::Pose2 scan_pose;  // world <- sensor of its scan
  std::uint64_t sequence = 0;
  std::uint16_t beam = 0;
};

// Mirror image of p across the line (same frame as the line).
inline Eigen::Vector2f reflect_across(const Line2& line, const Eigen::Vector2f& p) {
  return p - 2.0f * line.signed_distance(p) * line.normal;
}

// The segment's mirror image across the line (end points reflected, in the same order).
inline LineSegment mirrored(const LineSegment& s, const Line2& line) {
  LineSegment out = s;
  out.first = reflect_across(line, s.first);
  out.last = reflect_across(line, s.last);
  if (const auto l = line_through(out.first, out.last)) out.line = *l;
  return out;
}

// The segment stretched by margin_m at both ends (the line unchanged).
inline LineSegment stretched(const LineSegment& s, float margin_m) {
  LineSegment out = s;
  const Eigen::Vector2f d = s.last - s.first;
  const float length = d.norm();
  if (length > 0.0f) {
    out.first = s.first - margin_m * d / length;
    out.last = s.last + margin_m * d / length;
  }
  return out;
}

// `line` (world frame) expressed in the sensor frame of `world_from_sensor`.
Line2 to_sensor_frame(const Line2& line, const slam::Pose2& world_from_sensor);

// An object as one scan saw it: its sector (spanUpAngles() about the sensor) and its line, both
// in that scan's sensor frame.
struct ObjectView {
  Sector sector;
  Line2 line;
};

ObjectView view_from(const LineSegment& object_world, const slam::Pose2& world_from_sensor,
                     float margin_rad);

enum class Placement : unsigned char {
  kOutside,  // not in the sector, or the beam runs away from the line
  kFront,    // nearer than the line by more than epsilon (along the beam): valid
  kOn,       // within epsilon of the line along the beam: surface
  kBehind,   // further than the line by more than epsilon: affected
};

struct BeamPlacement {
  Placement placement = Placement::kOutside;
  float line_range_m = 0.0f;  // where the beam meets the line (when not outside)
};

// Where the sensor-frame point p stands against the object (Algorithm 11 lines 7-18).
BeamPlacement place(const ObjectView& view, const Eigen::Vector2f& p_sensor, float epsilon_m);

}  // namespace refmap::pipeline::postfilter
