#include "pipeline/postfilter/object_fit.hpp"

#include <algorithm>
#include <cmath>

#include "pipeline/splitmix64.hpp"

namespace refmap::pipeline::postfilter {

namespace {

std::vector<Eigen::Vector2f> points_of(std::span<const SurfaceSample> samples,
                                       std::span<const std::uint32_t> indices) {
  std::vector<Eigen::Vector2f> points;
  points.reserve(indices.size());
  for (const std::uint32_t i : indices) points.push_back(samples[i].point);
  return points;
}

int distinct_scans(std::span<const SurfaceSample> samples, std::span<const std::uint32_t> indices) {
  std::vector<std::uint32_t> scans;
  scans.reserve(indices.size());
  for (const std::uint32_t i : indices) scans.push_back(samples[i].scan);
  std::sort(scans.begin(), scans.end());
  return static_cast<int>(std::unique(scans.begin(), scans.end()) - scans.begin());
}

// Refit on the members and take the end points from their extreme projections.
FittedObject make_object(std::span<const SurfaceSample> samples, std::vector<std::uint32_t> members,
                         const Line2& fallback) {
  std::sort(members.begin(), members.end());
  const auto points = points_of(samples, members);
  FittedObject object;
  object.segment = segment_of(points, fit_line_tls(points).value_or(fallback));
  object.supporting_scans = distinct_scans(samples, members);
  object.samples = std::move(members);
  return object;
}

}  // namespace

bool same_object(const LineSegment& a, const LineSegment& b, const PostFilterOptions& options) {
  if (std::abs(a.line.normal.dot(b.line.normal)) < std::cos(options.merge_angle_rad)) return false;
  for (const auto& [line, p] : {std::pair{a.line, b.first}, std::pair{a.line, b.last},
                                std::pair{b.line, a.first}, std::pair{b.line, a.last}}) {
    if (std::abs(line.signed_distance(p)) > options.plane_epsilon_m) return false;
  }
  const Eigen::Vector2f along = a.line.direction();
  const float sa = along.dot(a.first), ta = along.dot(a.last);
  const float sb = along.dot(b.first), tb = along.dot(b.last);
  // < 0: they overlap.
  const float gap =
      std::max(std::min(sb, tb) - std::max(sa, ta), std::min(sa, ta) - std::max(sb, tb));
  return gap <= options.corner_gap_m;
}

bool lies_on(const LineSegment& part, const LineSegment& whole, const PostFilterOptions& options) {
  const Eigen::Vector2f along = whole.line.direction();
  const float s0 = along.dot(whole.first), s1 = along.dot(whole.last);
  const float lo = std::min(s0, s1) - options.corner_gap_m,
              hi = std::max(s0, s1) + options.corner_gap_m;
  for (const Eigen::Vector2f& p : {part.first, part.last}) {
    if (std::abs(whole.line.signed_distance(p)) > options.plane_epsilon_m) return false;
    const float s = along.dot(p);
    if (s < lo || s > hi) return false;
  }
  return true;
}

std::vector<FittedObject> fit_objects(std::span<const SurfaceSample> samples,
                                      const PostFilterOptions& options) {
  std::vector<FittedObject> objects;
  std::vector<std::uint32_t> remaining(samples.size());
  for (std::uint32_t i = 0; i < remaining.size(); ++i) remaining[i] = i;
  SplitMix64 rng(options.seed);
  const RansacOptions ransac{options.ransac_iterations, options.ransac_threshold_m};
  const auto min_points = static_cast<std::size_t>(options.min_object_points);
  std::vector<Eigen::Vector2f> subsample;
  std::vector<std::uint32_t> inliers, kept;

  while (static_cast<int>(objects.size()) < options.max_objects && remaining.size() >= min_points) {
    // Candidates are scored on an even subsample; the refit uses every remaining point.
    const std::size_t stride =
        (remaining.size() + static_cast<std::size_t>(options.ransac_max_points) - 1) /
        static_cast<std::size_t>(options.ransac_max_points);
    subsample.clear();
    for (std::size_t i = 0; i < remaining.size(); i += stride) {
      subsample.push_back(samples[remaining[i]].point);
    }
    const auto candidate = ransac_line(subsample, ransac, rng);
    if (!candidate) break;
    const auto collect = [&](const Line2& line) {
      inliers.clear();
      kept.clear();
      for (const std::uint32_t i : remaining) {
        const bool in = std::abs(line.signed_distance(samples[i].point)) <= ransac.threshold_m;
        (in ? inliers : kept).push_back(i);
      }
    };
    collect(candidate->line);
    const Line2 line = fit_line_tls(points_of(samples, inliers)).value_or(candidate->line);
    collect(line);
    if (inliers.size() < min_points) break;  // the best line is too weak: done
    remaining.swap(kept);

    // Split where neighbouring inliers along the line are more than corner_gap_m apart.
    const Eigen::Vector2f along = line.direction();
    std::stable_sort(inliers.begin(), inliers.end(), [&](std::uint32_t a, std::uint32_t b) {
      return along.dot(samples[a].point) < along.dot(samples[b].point);
    });
    std::size_t run_begin = 0;
    for (std::size_t i = 1; i <= inliers.size(); ++i) {
      const bool gap = i == inliers.size() ||
                       along.dot(samples[inliers[i]].point - samples[inliers[i - 1]].point) >
                           options.corner_gap_m;
      if (!gap) continue;
      std::vector<std::uint32_t> run(inliers.begin() + static_cast<std::ptrdiff_t>(run_begin),
                                     inliers.begin() + static_cast<std::ptrdiff_t>(i));
      run_begin = i;
      const float extent = along.dot(samples[run.back()].point - samples[run.front()].point);
      if (run.size() < min_points || extent < options.min_length_m ||
          distinct_scans(samples, run) < options.min_supporting_scans) {
        continue;  // an edge or corner artefact: its points are dropped with the line
      }
      objects.push_back(make_object(samples, std::move(run), line));
    }
  }

  // Merge the same object found as several pieces, until no pair is the same object.
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < objects.size() && !merged; ++i) {
      for (std::size_t j = i + 1; j < objects.size() && !merged; ++j) {
        if (!same_object(objects[i].segment, objects[j].segment, options)) continue;
        std::vector<std::uint32_t> members = objects[i].samples;
        members.insert(members.end(), objects[j].samples.begin(), objects[j].samples.end());
        objects[i] = make_object(samples, std::move(members), objects[i].segment.line);
        objects.erase(objects.begin() + static_cast<std::ptrdiff_t>(j));
        merged = true;
      }
    }
  }
  return objects;
}

}  // namespace refmap::pipeline::postfilter
