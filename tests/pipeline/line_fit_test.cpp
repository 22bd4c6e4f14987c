#include "pipeline/line_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pipeline/line_extraction.hpp"

namespace refmap::pipeline {
namespace {

using Points = std::vector<Eigen::Vector2f>;

// n points from p0 along unit direction d, spacing h (m).
Points on_line(Eigen::Vector2f p0, Eigen::Vector2f d, int n, float h) {
  Points points;
  for (int i = 0; i < n; ++i) points.push_back(p0 + static_cast<float>(i) * h * d.normalized());
  return points;
}

// Deterministic noise in [-amplitude, amplitude].
float noise(SplitMix64& rng, float amplitude) {
  return amplitude * (2.0f * static_cast<float>(rng.below(1u << 20)) / float(1u << 20) - 1.0f);
}

float max_abs_distance(const Points& points, const Line2& line) {
  float worst = 0.0f;
  for (const auto& p : points) worst = std::max(worst, std::abs(line.signed_distance(p)));
  return worst;
}

// Root mean square distance to `line` of the points within `threshold` of `selector`.
float rms_distance(const Points& points, const Line2& line, const Line2& selector,
                   float threshold) {
  double sum = 0.0;
  int count = 0;
  for (const auto& p : points) {
    if (std::abs(selector.signed_distance(p)) > threshold) continue;
    sum += double(line.signed_distance(p)) * line.signed_distance(p);
    ++count;
  }
  return static_cast<float>(std::sqrt(sum / std::max(count, 1)));
}

// Lines in every quadrant and orientation (the prototype's inlier test dropped a quadrant).
const std::vector<std::pair<Eigen::Vector2f, Eigen::Vector2f>> kLines = {
    {{2.0f, -1.0f}, {0.0f, 1.0f}}, {{-3.0f, 2.0f}, {1.0f, 0.0f}},   {{-1.0f, -4.0f}, {1.0f, 1.0f}},
    {{1.5f, 2.5f}, {-2.0f, 1.0f}}, {{-2.0f, -0.5f}, {0.3f, -1.0f}}, {{4.0f, 4.0f}, {1.0f, -1.0f}},
};

TEST(LineThrough, PassesThroughBothSamplesInEveryQuadrant) {
  for (const auto& [a, b] :
       std::vector<std::pair<Eigen::Vector2f, Eigen::Vector2f>>{{{1, 2}, {3, 5}},
                                                                {{-1, 2}, {-4, -3}},
                                                                {{-2, -2}, {3, -7}},
                                                                {{5, -1}, {5, 4}},
                                                                {{-3, 1}, {2, 1}}}) {
    const auto line = line_through(a, b);
    ASSERT_TRUE(line);
    EXPECT_NEAR(line->signed_distance(a), 0.0f, 1e-5f);
    EXPECT_NEAR(line->signed_distance(b), 0.0f, 1e-5f);
    EXPECT_NEAR(line->normal.norm(), 1.0f, 1e-6f);
  }
  EXPECT_FALSE(line_through({1, 1}, {1, 1}));
}

TEST(FitLineTls, ExactPointsLieOnTheFit) {
  for (const auto& [p0, d] : kLines) {
    const Points points = on_line(p0, d, 40, 0.02f);
    const auto line = fit_line_tls(points);
    ASSERT_TRUE(line);
    EXPECT_LT(max_abs_distance(points, *line), 1e-5f);
  }
  EXPECT_FALSE(fit_line_tls(Points{{1, 1}}));
  EXPECT_FALSE(fit_line_tls(Points{{1, 1}, {1, 1}, {1, 1}}));
}

TEST(Ransac, CandidatePassesThroughItsOwnSamples) {
  SplitMix64 rng(7);
  for (const auto& [p0, d] : kLines) {
    Points points = on_line(p0, d, 50, 0.02f);
    for (int i = 0; i < 20; ++i) points.push_back({noise(rng, 6.0f), noise(rng, 6.0f)});
    const auto candidate = ransac_line(points, {}, rng);
    ASSERT_TRUE(candidate);
    EXPECT_NE(candidate->sample_a, candidate->sample_b);
    EXPECT_NEAR(
        candidate->line.signed_distance(points[static_cast<std::size_t>(candidate->sample_a)]),
        0.0f, 1e-5f);
    EXPECT_NEAR(
        candidate->line.signed_distance(points[static_cast<std::size_t>(candidate->sample_b)]),
        0.0f, 1e-5f);
    EXPECT_GE(candidate->inlier_count, 50);
  }
}

TEST(Ransac, RobustFitWithOutliersPassesThroughTheLinePoints) {
  SplitMix64 rng(11);
  for (const auto& [p0, d] : kLines) {
    const Points exact = on_line(p0, d, 60, 0.015f);
    const auto truth = line_through(exact.front(), exact.back());
    Points points = exact;
    while (points.size() < 100) {  // outliers anywhere but in the inlier band
      const Eigen::Vector2f p(noise(rng, 8.0f), noise(rng, 8.0f));
      if (std::abs(truth->signed_distance(p)) > 0.1f) points.push_back(p);
    }
    const auto line = fit_line_robust(points, {}, rng);
    ASSERT_TRUE(line);
    EXPECT_LT(max_abs_distance(exact, *line), 1e-4f);
  }
}

TEST(Ransac, RefitOnInliersImprovesTheResidual) {
  SplitMix64 noise_rng(3);
  for (const auto& [p0, d] : kLines) {
    Points points = on_line(p0, d, 80, 0.01f);
    const Eigen::Vector2f n(-d.normalized().y(), d.normalized().x());
    for (auto& p : points) p += noise(noise_rng, 0.01f) * n;
    SplitMix64 rng_a(5), rng_b(5);  // the same draws: the refit starts from this candidate
    const auto candidate = ransac_line(points, {}, rng_a);
    const auto refit = fit_line_robust(points, {}, rng_b);
    ASSERT_TRUE(candidate && refit);
    // On the candidate's inliers (the set the refit used) the refit is the least-squares optimum.
    const float before = rms_distance(points, candidate->line, candidate->line, 0.04f);
    const float after = rms_distance(points, *refit, candidate->line, 0.04f);
    EXPECT_LT(after, before);
    EXPECT_LT(after, 0.007f);  // ~ the noise: uniform +-1 cm has an rms of 5.8 mm
  }
}

TEST(Ransac, SameSeedSameLine) {
  SplitMix64 noise_rng(9);
  Points points = on_line({1, 1}, {1, 2}, 50, 0.02f);
  for (int i = 0; i < 50; ++i) points.push_back({noise(noise_rng, 5.0f), noise(noise_rng, 5.0f)});
  SplitMix64 a(42), b(42);
  const auto first = ransac_line(points, {}, a);
  const auto second = ransac_line(points, {}, b);
  ASSERT_TRUE(first && second);
  EXPECT_EQ(first->sample_a, second->sample_a);
  EXPECT_EQ(first->sample_b, second->sample_b);
  EXPECT_EQ(first->line.offset, second->line.offset);
}

TEST(SegmentOf, ExtremesProjectedAndNormalFacesTheOrigin) {
  const Points points = {{2.01f, -0.5f}, {1.99f, 0.0f}, {2.0f, 0.7f}};
  Line2 line{{1.0f, 0.0f}, 2.0f};  // x = 2, normal pointing away from the origin
  const LineSegment segment = segment_of(points, line);
  EXPECT_NEAR(segment.first.x(), 2.0f, 1e-6f);
  EXPECT_NEAR(segment.last.x(), 2.0f, 1e-6f);
  EXPECT_NEAR(std::min(segment.first.y(), segment.last.y()), -0.5f, 1e-6f);
  EXPECT_NEAR(std::max(segment.first.y(), segment.last.y()), 0.7f, 1e-6f);
  EXPECT_LT(segment.line.signed_distance({3.0f, 0.0f}), 0.0f);  // behind: negative
  EXPECT_GT(segment.line.signed_distance({0.0f, 0.0f}), 0.0f);  // sensor side: positive
  EXPECT_EQ(segment.inlier_count, 3);
  EXPECT_NEAR(segment.mean_residual_m, 0.02f / 3.0f, 1e-6f);
}

TEST(LineExtractor, SplitsCollinearPointsAtAGap) {
  Points points = on_line({2.0f, -1.0f}, {0, 1}, 30, 0.01f);  // y in [-1, -0.71]
  for (const auto& p : on_line({2.0f, 0.0f}, {0, 1}, 30, 0.01f)) points.push_back(p);  // gap 0.71 m
  LineExtractionOptions options;
  SplitMix64 rng(1);
  EXPECT_EQ(LineExtractor(options).extract(points, rng).count, 2);
  options.max_gap_m = 1.0f;
  EXPECT_EQ(LineExtractor(options).extract(points, rng).count, 1);
}

TEST(LineExtractor, FindsTwoLinesAndIgnoresTooFewPoints) {
  Points points = on_line({2.0f, -1.0f}, {0, 1}, 40, 0.02f);
  for (const auto& p : on_line({-1.0f, 3.0f}, {1, 0}, 25, 0.02f)) points.push_back(p);
  for (const auto& p : on_line({-3.0f, -3.0f}, {1, 1}, 5, 0.02f)) points.push_back(p);  // < 10
  SplitMix64 rng(2);
  const LineSegments lines = LineExtractor(LineExtractionOptions{}).extract(points, rng);
  ASSERT_EQ(lines.count, 2);
  EXPECT_EQ(lines.items[0].inlier_count, 40);
  EXPECT_EQ(lines.items[1].inlier_count, 25);
}

TEST(LineExtractor, AFarPointInTheBandDoesNotTiltTheObject) {
  // A RANSAC line is infinite: a stray point 3 cm off it but 5 m away is an inlier and would
  // tilt a plain refit; split at gaps, it is its own (too small) run and the object stays exact.
  const Points exact = on_line({2.0f, -0.5f}, {0, 1}, 50, 0.02f);
  Points points = exact;
  points.push_back({2.03f, 5.0f});
  SplitMix64 rng(4);
  const LineSegments lines = LineExtractor(LineExtractionOptions{}).extract(points, rng);
  ASSERT_EQ(lines.count, 1);
  EXPECT_EQ(lines.items[0].inlier_count, 50);
  EXPECT_LT(max_abs_distance(exact, lines.items[0].line), 1e-5f);
  EXPECT_NEAR(lines.items[0].first.y(), -0.5f, 1e-5f);
  EXPECT_NEAR(lines.items[0].last.y(), 0.48f, 1e-5f);
}

}  // namespace
}  // namespace refmap::pipeline
