// Where a mirror really ends. Its surface echoes only near perpendicular incidence, so the
// surface points may stop short of an end no scan faced squarely (office-mirror: the last
// 3.5 cm). Every beam that hits the mirror is reflected, though, echo or not: a behind point
// whose mirror image lands on a directly seen surface came through the mirror, and the beam met
// the line inside the mirror. The extreme such meeting points, over many scans, mark its ends.
#pragma once

#include <Eigen/Core>
#include <span>

#include "pipeline/line_fit.hpp"
#include "pipeline/postfilter/history_geometry.hpp"
#include "slam/model_index.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline::postfilter {

struct ReflectionExtentOptions {
  float match_m = 0.05f;  // mirror image within this of a valid point: came via the mirror
  // The end is the edge_rank-th (at least the 1 %-th) most extreme per-scan meeting point:
  // robust to that many scans whose chance match lies beyond the end.
  int edge_rank = 3;
  float max_extension_m = 0.15f;  // the ends move outwards by at most this (never inwards)
};

// `mirror` (world frame) with its ends moved out to the reflections' extent. `valid_index`
// indexes the directly seen (valid) points; `transform` (valid <- mirrored) is the back-projection
// check's result.
LineSegment extend_by_reflections(const LineSegment& mirror, std::span<const BehindPoint> behind,
                                  const slam::ModelIndex& valid_index, const slam::Pose2& transform,
                                  const ReflectionExtentOptions& options);

}  // namespace refmap::pipeline::postfilter
