#include "pipeline/postfilter/reflection_extent.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "slam/reflection.hpp"

namespace refmap::pipeline::postfilter {

bool misses(const Eigen::Vector2f& viewpoint, const Eigen::Vector2f& point,
            const LineSegment& segment) {
  const Eigen::Vector2f d = point - viewpoint;
  return !slam::beam_crossing(viewpoint, d, segment.first, segment.last, d.norm()).has_value();
}

bool seen_directly_past(const ValidCellViews& cell, const LineSegment& stretched) {
  int direct = 0;
  for (int k = 0; k < cell.view_count && direct < 2; ++k)
    direct += misses(cell.views[static_cast<std::size_t>(k)], cell.centroid, stretched) ? 1 : 0;
  return direct >= 2;
}

void drop_seen_directly(std::vector<BehindPoint>& points, const ScanHistory& history,
                        const LineSegment& stretched) {
  std::erase_if(points, [&](const BehindPoint& p) {
    const std::optional<ValidCellViews> cell = history.valid_cell_at(p.world);
    return cell && seen_directly_past(*cell, stretched);
  });
}

void drop_met_elsewhere(std::vector<BehindPoint>& points, std::span<const LineSegment> others) {
  std::erase_if(points, [&](const BehindPoint& p) {
    const Eigen::Vector2f origin = p.scan_pose.translation().cast<float>();
    return std::any_of(others.begin(), others.end(),
                       [&](const LineSegment& o) { return !misses(origin, p.world, o); });
  });
}

LineSegment extend_by_reflections(const LineSegment& mirror, std::span<const BehindPoint> behind,
                                  const slam::ModelIndex& valid_index, const slam::Pose2& transform,
                                  const ReflectionExtentOptions& options) {
  const Line2& line = mirror.line;
  const Eigen::Vector2f along = line.direction();
  const float s_first = along.dot(mirror.first), s_last = along.dot(mirror.last);
  const float s_lo = std::min(s_first, s_last), s_hi = std::max(s_first, s_last);
  // Per scan (behind points come grouped by scan) the extreme meeting points along the line.
  std::vector<float> lows, highs;
  float scan_lo = std::numeric_limits<float>::max(), scan_hi = std::numeric_limits<float>::lowest();
  const auto close_scan = [&] {
    if (scan_lo <= scan_hi) {
      lows.push_back(scan_lo);
      highs.push_back(scan_hi);
    }
    scan_lo = std::numeric_limits<float>::max();
    scan_hi = std::numeric_limits<float>::lowest();
  };
  for (std::size_t i = 0; i < behind.size(); ++i) {
    if (i > 0 && behind[i].sequence != behind[i - 1].sequence) close_scan();
    const BehindPoint& b = behind[i];
    // A point this close behind the line is its own mirror image to within the match distance:
    // a surface just behind the mirror's plane (the cabinet it leans on) would match itself.
    if (std::abs(line.normal.dot(b.world) - line.offset) < 2.0f * options.match_m) continue;
    const Eigen::Vector2f image = transform * reflect_across(line, b.world);
    const int nearest = valid_index.nearest(image, options.match_m);
    if (nearest < 0) continue;
    // Where the beam from the sensor to the point meets the line.
    const Eigen::Vector2f origin = b.scan_pose.translation().cast<float>();
    const Eigen::Vector2f direction = b.world - origin;
    const float denominator = line.normal.dot(direction);
    if (std::abs(denominator) < 1e-6f) continue;
    const float t = (line.offset - line.normal.dot(origin)) / denominator;
    if (!(t > 0.0f && t < 1.0f)) continue;
    const float s = along.dot(origin + t * direction);
    scan_lo = std::min(scan_lo, s);
    scan_hi = std::max(scan_hi, s);
  }
  close_scan();
  // At least edge_rank, and 1 % of the scans: chance matches grow with the history.
  const auto rank =
      std::max(static_cast<std::size_t>(std::max(options.edge_rank, 1)), lows.size() / 100);
  float new_lo = s_lo, new_hi = s_hi;
  if (lows.size() >= rank) {
    std::nth_element(lows.begin(), lows.begin() + static_cast<std::ptrdiff_t>(rank - 1),
                     lows.end());
    new_lo = std::clamp(lows[rank - 1], s_lo - options.max_extension_m, s_lo);
    std::nth_element(highs.begin(), highs.begin() + static_cast<std::ptrdiff_t>(rank - 1),
                     highs.end(), std::greater<float>());
    new_hi = std::clamp(highs[rank - 1], s_hi, s_hi + options.max_extension_m);
  }
  LineSegment out = mirror;
  const Eigen::Vector2f base = line.offset * line.normal;
  const bool forward = s_first <= s_last;  // keep first/last in their order along the line
  out.first = base + (forward ? new_lo : new_hi) * along;
  out.last = base + (forward ? new_hi : new_lo) * along;
  return out;
}

}  // namespace refmap::pipeline::postfilter
