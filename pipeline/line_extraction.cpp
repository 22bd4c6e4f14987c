#include "pipeline/line_extraction.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::pipeline {

LineSegments LineExtractor::extract(std::span<const Eigen::Vector2f> points, SplitMix64& rng) {
  LineSegments objects;
  auto remaining_count = static_cast<int>(std::min<std::size_t>(points.size(), kMaxLinePoints));
  std::copy_n(points.begin(), remaining_count, remaining_.begin());
  const int max_objects = std::clamp(options_.max_objects, 0, kMaxLineObjects);

  while (objects.count < max_objects && remaining_count >= options_.min_object_points) {
    const auto line = fit_line_robust(
        {remaining_.data(), static_cast<std::size_t>(remaining_count)}, options_.ransac, rng);
    if (!line) break;
    // Move the refit line's inliers out of the remaining points (kept in order).
    int inlier_count = 0, kept = 0;
    for (int i = 0; i < remaining_count; ++i) {
      const auto& p = remaining_[static_cast<std::size_t>(i)];
      if (std::abs(line->signed_distance(p)) <= options_.ransac.threshold_m) {
        inliers_[static_cast<std::size_t>(inlier_count++)] = p;
      } else {
        remaining_[static_cast<std::size_t>(kept++)] = p;
      }
    }
    remaining_count = kept;
    if (inlier_count < options_.min_object_points) break;  // the best line is too weak: done

    // Split where neighbouring inliers along the line are more than max_gap_m apart; each
    // piece with enough points is one object, refit on its own points.
    const Eigen::Vector2f along = line->direction();
    const auto first = inliers_.begin();
    std::sort(first, first + inlier_count, [&](const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
      return along.dot(a) < along.dot(b);
    });
    int run_begin = 0;
    for (int i = 1; i <= inlier_count && objects.count < max_objects; ++i) {
      const bool gap = i == inlier_count ||
                       along.dot(inliers_[static_cast<std::size_t>(i)] -
                                 inliers_[static_cast<std::size_t>(i - 1)]) > options_.max_gap_m;
      if (!gap) continue;
      const std::span<const Eigen::Vector2f> run(inliers_.data() + run_begin,
                                                 static_cast<std::size_t>(i - run_begin));
      if (static_cast<int>(run.size()) >= options_.min_object_points) {
        objects.items[static_cast<std::size_t>(objects.count++)] =
            segment_of(run, fit_line_tls(run).value_or(*line));
      }
      run_begin = i;
    }
  }
  return objects;
}

}  // namespace refmap::pipeline
