// Where a mirror really ends. Its surface echoes only near perpendicular incidence, so the
// surface points may stop short of an end no scan faced squarely (office-mirror: the last
// 3.5 cm). Every beam that hits the mirror is reflected, though, echo or not: a behind point
// whose mirror image lands on a directly seen surface came through the mirror, and the beam met
// the line inside the mirror. The extreme such meeting points, over many scans, mark its ends.
//
// The image test alone is circular where phantoms are among the valid points (a reflection the
// Pre-Filter did not flag): a real wall seen just past the mirror's end has its own phantom as
// its image. So a point that is itself a surface seen directly, past the mirror, is no evidence
// of a reflection (`seen_directly_past`).
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "pipeline/line_fit.hpp"
#include "pipeline/postfilter/history_geometry.hpp"
#include "pipeline/postfilter/scan_history.hpp"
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

// The sight line viewpoint -> point misses `segment` (world frame; the segment closed).
bool misses(const Eigen::Vector2f& viewpoint, const Eigen::Vector2f& point,
            const LineSegment& segment);

// The valid-grid cell is a surface seen from at least two viewpoints whose sight lines to it
// miss `stretched` (the mirror stretched by its largest extension): a beam past the mirror's
// end that ends there met a real surface, however its mirror image lies. Two, as the map update
// asks of a directly seen surface (docs/map-update.md): one line may graze the end.
bool seen_directly_past(const ValidCellViews& cell, const LineSegment& stretched);

// Drops the points whose valid-grid cell in `history` is seen directly past `stretched`.
void drop_seen_directly(std::vector<BehindPoint>& points, const ScanHistory& history,
                        const LineSegment& stretched);

// Drops the points whose sight line (scan pose -> point) meets one of `others`, the run's other
// objects: such a beam may have been reflected (or let through) there, so its point says nothing
// about where this mirror ends (metal-lobby: beams past a column's corner that met the wall's
// steel cladding, whose phantoms mirror onto the cladding's own).
void drop_met_elsewhere(std::vector<BehindPoint>& points, std::span<const LineSegment> others);

// `mirror` (world frame) with its ends moved out to the reflections' extent. `valid_index`
// indexes the directly seen (valid) points; `transform` (valid <- mirrored) is the back-projection
// check's result.
LineSegment extend_by_reflections(const LineSegment& mirror, std::span<const BehindPoint> behind,
                                  const slam::ModelIndex& valid_index, const slam::Pose2& transform,
                                  const ReflectionExtentOptions& options);

}  // namespace refmap::pipeline::postfilter
