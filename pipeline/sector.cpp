#include "pipeline/sector.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::pipeline {

float wrap_to_two_pi(float angle_rad) {
  const float wrapped = angle_rad - kTwoPi * std::floor(angle_rad / kTwoPi);
  return wrapped >= kTwoPi ? 0.0f : wrapped;  // rounding can land exactly on 2 pi
}

Sector span_up_angles(const Eigen::Vector2f& a, const Eigen::Vector2f& b, float margin_rad) {
  const float angle_a = std::atan2(a.y(), a.x());
  const float angle_b = std::atan2(b.y(), b.x());
  float start = angle_a;
  float width = wrap_to_two_pi(angle_b - angle_a);
  if (width > 0.5f * kTwoPi) {  // b is clockwise of a: the arc runs from b to a
    start = angle_b;
    width = kTwoPi - width;
  }
  const float margin = std::max(margin_rad, 0.0f);
  return Sector{start - margin, std::min(width + 2.0f * margin, kTwoPi)};
}

}  // namespace refmap::pipeline
