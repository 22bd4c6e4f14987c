#include "pipeline/line_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace refmap::pipeline {

namespace {

constexpr float kMinSampleSeparationM = 1e-6f;

// Running mean and scatter matrix (Welford, in doubles) of a point set, for the TLS fit.
class ScatterSums {
 public:
  void add(const Eigen::Vector2f& p) {
    const Eigen::Vector2d q = p.cast<double>();
    ++count_;
    const Eigen::Vector2d delta = q - mean_;
    mean_ += delta / static_cast<double>(count_);
    const Eigen::Vector2d delta2 = q - mean_;
    sxx_ += delta.x() * delta2.x();
    syy_ += delta.y() * delta2.y();
    sxy_ += delta.x() * delta2.y();
  }

  // Line through the mean along the principal axis, at angle 0.5 * atan2(2 sxy, sxx - syy).
  std::optional<Line2> line() const {
    if (count_ < 2 || !(sxx_ + syy_ > 0.0)) return std::nullopt;
    const double theta = 0.5 * std::atan2(2.0 * sxy_, sxx_ - syy_);
    const Eigen::Vector2d normal(-std::sin(theta), std::cos(theta));
    Line2 result;
    result.normal = normal.cast<float>();
    result.offset = static_cast<float>(normal.dot(mean_));
    return result;
  }

 private:
  long count_ = 0;
  Eigen::Vector2d mean_ = Eigen::Vector2d::Zero();
  double sxx_ = 0.0, syy_ = 0.0, sxy_ = 0.0;
};

}  // namespace

std::optional<Line2> line_through(const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  const Eigen::Vector2f d = b - a;
  const float length = d.norm();
  if (!(length > kMinSampleSeparationM)) return std::nullopt;
  Line2 line;
  line.normal = Eigen::Vector2f(-d.y(), d.x()) / length;
  line.offset = line.normal.dot(a);  // from a only; b is on it since normal . (b - a) = 0
  return line;
}

std::optional<Line2> fit_line_tls(std::span<const Eigen::Vector2f> points) {
  ScatterSums sums;
  for (const auto& p : points) sums.add(p);
  return sums.line();
}

int count_inliers(std::span<const Eigen::Vector2f> points, const Line2& line, float threshold_m) {
  int count = 0;
  for (const auto& p : points) count += std::abs(line.signed_distance(p)) <= threshold_m ? 1 : 0;
  return count;
}

std::optional<RansacCandidate> ransac_line(std::span<const Eigen::Vector2f> points,
                                           const RansacOptions& options, SplitMix64& rng) {
  if (points.size() < 2) return std::nullopt;
  const auto n = static_cast<std::uint32_t>(points.size());
  const float t2 = options.threshold_m * options.threshold_m;
  std::optional<RansacCandidate> best;
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    const auto a = static_cast<int>(rng.below(n));
    const auto b = static_cast<int>(rng.below(n - 1));
    const int second = b >= a ? b + 1 : b;  // distinct from a, still uniform
    const auto line =
        line_through(points[static_cast<std::size_t>(a)], points[static_cast<std::size_t>(second)]);
    if (!line) continue;
    RansacCandidate candidate{*line, 0, 0.0, a, second};
    for (const auto& p : points) {
      const float d = line->signed_distance(p);
      candidate.inlier_count += d * d <= t2 ? 1 : 0;
      candidate.cost += std::min(d * d, t2);
    }
    if (!best || candidate.cost < best->cost) best = candidate;
  }
  return best;
}

std::optional<Line2> fit_line_robust(std::span<const Eigen::Vector2f> points,
                                     const RansacOptions& options, SplitMix64& rng) {
  const auto candidate = ransac_line(points, options, rng);
  if (!candidate) return std::nullopt;
  // Refit on the inliers (the two-point candidate only selects them).
  ScatterSums sums;
  for (const auto& p : points) {
    if (std::abs(candidate->line.signed_distance(p)) <= options.threshold_m) sums.add(p);
  }
  return sums.line().value_or(candidate->line);
}

LineSegment segment_of(std::span<const Eigen::Vector2f> points, const Line2& line) {
  LineSegment segment;
  segment.line = line;
  if (segment.line.offset > 0.0f) {  // origin must be on the normal's side: -offset >= 0
    segment.line.normal = -segment.line.normal;
    segment.line.offset = -segment.line.offset;
  }
  const Eigen::Vector2f along = segment.line.direction();
  float s_min = std::numeric_limits<float>::max();
  float s_max = std::numeric_limits<float>::lowest();
  double residual_sum = 0.0;
  for (const auto& p : points) {
    const float s = along.dot(p);
    s_min = std::min(s_min, s);
    s_max = std::max(s_max, s);
    residual_sum += std::abs(segment.line.signed_distance(p));
  }
  // Foot of a point at arc position s: offset * normal + s * along.
  const Eigen::Vector2f base = segment.line.offset * segment.line.normal;
  segment.first = base + s_min * along;
  segment.last = base + s_max * along;
  segment.inlier_count = static_cast<int>(points.size());
  segment.mean_residual_m =
      points.empty() ? 0.0f : static_cast<float>(residual_sum / static_cast<double>(points.size()));
  return segment;
}

}  // namespace refmap::pipeline
