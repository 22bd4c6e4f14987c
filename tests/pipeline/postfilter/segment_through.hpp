// A fitted surface segment for the Post-Filter tests: the line through two points, from a to b.
#pragma once

#include <Eigen/Core>

#include "pipeline/line_fit.hpp"

namespace refmap::pipeline::postfilter::testing {

inline LineSegment segment(Eigen::Vector2f a, Eigen::Vector2f b) {
  LineSegment s;
  s.first = a;
  s.last = b;
  s.line = *line_through(a, b);
  return s;
}

}  // namespace refmap::pipeline::postfilter::testing
