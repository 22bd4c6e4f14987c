// The angular sector an object subtends as seen from the sensor: spanUpAngles() of the thesis
// (section 6.1.2 D, Figure 6.5, Algorithm 9 line 7). Angles in radians, counter-clockwise, in
// the sensor frame (the sensor at the origin, so this is not an angle about the map origin).
#pragma once

#include <Eigen/Core>

namespace refmap::pipeline {

inline constexpr float kTwoPi = 6.283185307179586f;

// Angle mapped into [0, 2 pi).
float wrap_to_two_pi(float angle_rad);

// The arc from start_rad counter-clockwise through width_rad (0 <= width_rad <= 2 pi). An arc
// that crosses +-pi is one arc, not two.
struct Sector {
  float start_rad = 0.0f;
  float width_rad = 0.0f;

  bool contains(float angle_rad) const {
    return wrap_to_two_pi(angle_rad - start_rad) <= width_rad;
  }
};

// The smaller arc between the directions of a and b as seen from the origin (a segment not
// through the origin subtends less than pi), widened by margin_rad on each side.
Sector span_up_angles(const Eigen::Vector2f& a, const Eigen::Vector2f& b, float margin_rad = 0.0f);

}  // namespace refmap::pipeline
