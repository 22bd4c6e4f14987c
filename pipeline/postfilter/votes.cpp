#include "pipeline/postfilter/votes.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "pipeline/postfilter/history_geometry.hpp"
#include "pipeline/postfilter/point_icp.hpp"

namespace refmap::pipeline::postfilter {

IntensityFactorVote intensity_factor_vote(std::span<const IntensitySample> surface,
                                          std::span<const IntensitySample> behind,
                                          const PostFilterOptions& options) {
  return intensity_factor(surface, behind, options.fall_off_exponent(), options.min_vote_points,
                          options.intensity_factor_threshold);
}

BackprojectionVote backprojection_vote(const Line2& line, std::span<const Eigen::Vector2f> behind,
                                       std::span<const Eigen::Vector2f> valid,
                                       const PostFilterOptions& options) {
  BackprojectionVote vote;
  if (static_cast<int>(behind.size()) < options.icp_min_points || valid.empty()) return vote;
  // Even subsample of the mirrored points (deterministic).
  const std::size_t limit = static_cast<std::size_t>(options.icp_max_source_points);
  const std::size_t stride = (behind.size() + limit - 1) / limit;
  std::vector<Eigen::Vector2f> mirrored;
  mirrored.reserve(behind.size() / stride + 1);
  for (std::size_t i = 0; i < behind.size(); i += stride) {
    mirrored.push_back(reflect_across(line, behind[i]));
  }
  vote.points = static_cast<int>(mirrored.size());
  PointIcpOptions icp;
  icp.max_iterations = options.icp_max_iterations;
  icp.max_correspondence_m = options.icp_max_correspondence_m;
  icp.inlier_m = options.icp_inlier_m;
  const PointIcpResult result = point_icp(mirrored, valid, icp);
  vote.converged = result.converged;
  vote.transform = result.transform;
  vote.translation_m = static_cast<float>(std::hypot(result.transform.x, result.transform.y));
  vote.rotation_rad = static_cast<float>(std::abs(result.transform.yaw));
  vote.fitness = result.fitness;
  const bool mirror = result.converged && vote.translation_m <= options.icp_max_translation_m &&
                      vote.rotation_rad <= options.icp_max_rotation_rad &&
                      vote.fitness >= options.icp_min_fitness;
  vote.vote = mirror ? Vote::kMirror : Vote::kGlass;
  return vote;
}

std::vector<Eigen::Vector2f> reflection_targets(std::span<const Eigen::Vector2f> valid,
                                                std::span<const LineSegment> segments,
                                                std::size_t except, float spacing_m) {
  std::vector<Eigen::Vector2f> out(valid.begin(), valid.end());
  for (std::size_t c = 0; c < segments.size(); ++c) {
    if (c == except) continue;
    const LineSegment& s = segments[c];
    const int steps = std::max(1, static_cast<int>(std::ceil(s.length_m() / spacing_m)));
    for (int i = 0; i <= steps; ++i)
      out.push_back(s.first + (s.last - s.first) * (static_cast<float>(i) / steps));
  }
  return out;
}

VariationVote variation_vote(std::span<const IntensitySample> behind,
                             const PostFilterOptions& options) {
  VariationVote vote;
  std::vector<std::pair<std::uint32_t, float>> by_scan;
  by_scan.reserve(behind.size());
  for (const auto& s : behind) by_scan.emplace_back(s.scan, s.intensity);
  std::sort(by_scan.begin(), by_scan.end());
  int near = 0, counted = 0;
  std::vector<float> values;
  for (std::size_t begin = 0; begin < by_scan.size();) {
    std::size_t end = begin;
    while (end < by_scan.size() && by_scan[end].first == by_scan[begin].first) ++end;
    if (end - begin >= 3) {  // a median of fewer says nothing about variation
      values.clear();
      for (std::size_t i = begin; i < end; ++i) values.push_back(by_scan[i].second);
      // Lower median for even counts (the element itself, not an average).
      const auto middle = values.begin() + static_cast<std::ptrdiff_t>((values.size() - 1) / 2);
      std::nth_element(values.begin(), middle, values.end());
      const float median = *middle;
      for (const float v : values) near += std::abs(v - median) <= options.variation_band * median;
      counted += static_cast<int>(values.size());
    }
    begin = end;
  }
  vote.points = counted;
  if (counted < options.min_vote_points) return vote;
  vote.value = static_cast<float>(near) / static_cast<float>(counted);
  vote.vote = vote.value >= options.variation_threshold ? Vote::kGlass : Vote::kMirror;
  return vote;
}

}  // namespace refmap::pipeline::postfilter
