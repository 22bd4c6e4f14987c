// 2D line fitting for the Pre-Filter's findLine() (thesis section 6.1.2 C, Algorithm 9 line 6):
// RANSAC [Fischler and Bolles, 1981] on point pairs, then a total-least-squares refit on the
// inliers. Units: metres; frame: whatever frame the points are in (the sensor frame here).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>

#include "pipeline/splitmix64.hpp"

namespace refmap::pipeline {

// Infinite line {p : normal . p = offset}, |normal| = 1.
struct Line2 {
  Eigen::Vector2f normal{0.0f, 1.0f};
  float offset = 0.0f;

  // Perpendicular signed distance (m), positive on the side the normal points to.
  float signed_distance(const Eigen::Vector2f& p) const { return normal.dot(p) - offset; }
  // Unit direction along the line (normal rotated by -90 degrees).
  Eigen::Vector2f direction() const { return {normal.y(), -normal.x()}; }
};

// A fitted object surface: the extreme inliers projected onto the fitted line.
struct LineSegment {
  Eigen::Vector2f first{0.0f, 0.0f};
  Eigen::Vector2f last{0.0f, 0.0f};
  Line2 line;  // normal oriented towards the frame origin (the sensor)
  int inlier_count = 0;
  float mean_residual_m = 0.0f;  // mean |perpendicular distance| of the inliers

  float length_m() const { return (last - first).norm(); }
};

// The line through a and b; nullopt when they (nearly) coincide. Both lie on it exactly, up to
// float rounding: the offset is taken from a, and the normal is perpendicular to b - a.
std::optional<Line2> line_through(const Eigen::Vector2f& a, const Eigen::Vector2f& b);

// Total least squares (principal axis of the scatter): minimises the sum of squared
// perpendicular distances. nullopt for fewer than 2 points or all points coincident.
std::optional<Line2> fit_line_tls(std::span<const Eigen::Vector2f> points);

// Inliers: |perpendicular distance| <= threshold_m (all directions alike).
int count_inliers(std::span<const Eigen::Vector2f> points, const Line2& line, float threshold_m);

struct RansacOptions {
  int iterations = 100;       // appendix A.5.1 ransac_iterations
  float threshold_m = 0.04f;  // appendix A.5.1 ransac_threshold
};

struct RansacCandidate {
  Line2 line;  // passes through points[sample_a] and points[sample_b]
  int inlier_count = 0;
  double cost = 0.0;  // MSAC: sum over all points of min(d^2, threshold^2), m^2
  int sample_a = 0, sample_b = 0;
};

// RANSAC on point pairs, candidates ranked by the MSAC cost [Torr and Zisserman, 2000] rather
// than the bare inlier count, so a line tilted to catch one more stray point loses to the one
// the inliers actually lie on. The first best candidate wins ties; nullopt if no iteration drew
// two distinct points.
std::optional<RansacCandidate> ransac_line(std::span<const Eigen::Vector2f> points,
                                           const RansacOptions& options, SplitMix64& rng);

// RANSAC, then a TLS refit on the candidate's inliers.
std::optional<Line2> fit_line_robust(std::span<const Eigen::Vector2f> points,
                                     const RansacOptions& options, SplitMix64& rng);

// Segment of `line` spanned by `points` (their extremes along the line, projected onto it);
// the normal is flipped to face the origin. Requires points non-empty.
LineSegment segment_of(std::span<const Eigen::Vector2f> points, const Line2& line);

}  // namespace refmap::pipeline
