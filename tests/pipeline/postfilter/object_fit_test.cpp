// The object fit over a history's surface points: end points, merging the same object seen from
// different places, splitting different ones, and dropping edge/corner artefacts.
#include "pipeline/postfilter/object_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pipeline/splitmix64.hpp"
#include "tests/pipeline/postfilter/segment_through.hpp"

namespace refmap::pipeline::postfilter {
namespace {

// Points on a..b every `step` m, with +-noise perpendicular jitter, spread over `scans` scans.
void add_line(std::vector<SurfaceSample>& out, Eigen::Vector2f a, Eigen::Vector2f b, float step,
              std::uint32_t first_scan, std::uint32_t scans, float noise = 0.005f) {
  SplitMix64 rng(first_scan + 17);
  const Eigen::Vector2f d = (b - a).normalized();
  const Eigen::Vector2f n(-d.y(), d.x());
  const int count = static_cast<int>(std::round((b - a).norm() / step));
  for (int i = 0; i <= count; ++i) {
    const float jitter = noise * (static_cast<float>(rng.below(2001)) / 1000.0f - 1.0f);
    out.push_back({a + (b - a) * (static_cast<float>(i) / count) + jitter * n,
                   first_scan + static_cast<std::uint32_t>(i) % scans});
  }
}

float end_error(const LineSegment& s, Eigen::Vector2f a, Eigen::Vector2f b) {
  return std::min(std::max((s.first - a).norm(), (s.last - b).norm()),
                  std::max((s.first - b).norm(), (s.last - a).norm()));
}

TEST(FitObjects, EndPointsAreTheExtremeProjectedInliers) {
  std::vector<SurfaceSample> samples;
  add_line(samples, {1.0f, 2.0f}, {1.4f, 2.3f}, 0.005f, 0, 10, 0.0f);
  const auto objects = fit_objects(samples, PostFilterOptions{});
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_LT(end_error(objects[0].segment, {1.0f, 2.0f}, {1.4f, 2.3f}), 1e-4f);
  EXPECT_NEAR(objects[0].segment.length_m(), 0.5f, 1e-4f);
  EXPECT_EQ(objects[0].supporting_scans, 10);
  EXPECT_EQ(objects[0].samples.size(), samples.size());
}

TEST(FitObjects, SameObjectSeenFromDifferentPlacesIsMerged) {
  // Two overlapping halves of one mirror, each from its own scans, slightly different noise.
  std::vector<SurfaceSample> samples;
  add_line(samples, {2.0f, 0.0f}, {2.0f, 0.35f}, 0.004f, 0, 5);
  add_line(samples, {2.002f, 0.25f}, {2.002f, 0.6f}, 0.004f, 100, 5);
  const auto objects = fit_objects(samples, PostFilterOptions{});
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_LT(end_error(objects[0].segment, {2.0f, 0.0f}, {2.0f, 0.6f}), 0.01f);
  EXPECT_EQ(objects[0].supporting_scans, 10);
}

TEST(FitObjects, CollinearPiecesWithASmallGapAreOneObjectALargeGapTwo) {
  PostFilterOptions options;  // corner_gap_m = 0.15
  std::vector<SurfaceSample> close, far;
  add_line(close, {0.0f, 1.0f}, {0.5f, 1.0f}, 0.005f, 0, 5);
  add_line(close, {0.6f, 1.0f}, {1.1f, 1.0f}, 0.005f, 10, 5);  // 10 cm gap: a mullion
  EXPECT_EQ(fit_objects(close, options).size(), 1u);
  add_line(far, {0.0f, 1.0f}, {0.5f, 1.0f}, 0.005f, 0, 5);
  add_line(far, {0.8f, 1.0f}, {1.3f, 1.0f}, 0.005f, 10, 5);  // 30 cm gap: two objects
  const auto two = fit_objects(far, options);
  ASSERT_EQ(two.size(), 2u);
  const bool first_left = two[0].segment.first.x() + two[0].segment.last.x() < 1.0f;
  const LineSegment& left = first_left ? two[0].segment : two[1].segment;
  const LineSegment& right = first_left ? two[1].segment : two[0].segment;
  EXPECT_LT(end_error(left, {0.0f, 1.0f}, {0.5f, 1.0f}), 0.01f);
  EXPECT_LT(end_error(right, {0.8f, 1.0f}, {1.3f, 1.0f}), 0.01f);
}

TEST(FitObjects, ParallelAndCrossingObjectsStaySeparate) {
  std::vector<SurfaceSample> samples;
  add_line(samples, {0.0f, 0.0f}, {1.0f, 0.0f}, 0.005f, 0, 5);
  add_line(samples, {0.0f, 0.2f}, {1.0f, 0.2f}, 0.005f, 10, 5);  // 20 cm behind: another object
  add_line(samples, {3.0f, 0.0f}, {3.5f, 0.5f}, 0.005f, 20, 5);  // at 45 degrees elsewhere
  EXPECT_EQ(fit_objects(samples, PostFilterOptions{}).size(), 3u);
}

TEST(FitObjects, CornerClustersShortEdgesAndSingleScansAreNoObjects) {
  PostFilterOptions options;  // 20 points, 3 scans, 10 cm
  std::vector<SurfaceSample> samples;
  SplitMix64 rng(3);
  // Jumping-edge echoes piling up at three corners over many scans: 2 cm blobs.
  for (const Eigen::Vector2f& corner :
       {Eigen::Vector2f(1, 1), Eigen::Vector2f(2.6f, 1.9f), Eigen::Vector2f(3, 2.3f)}) {
    for (std::uint32_t i = 0; i < 300; ++i) {
      const float dx = 0.02f * (static_cast<float>(rng.below(1001)) / 1000.0f - 0.5f);
      const float dy = 0.02f * (static_cast<float>(rng.below(1001)) / 1000.0f - 0.5f);
      samples.push_back({corner + Eigen::Vector2f(dx, dy), i});
    }
  }
  add_line(samples, {5.0f, 0.0f}, {5.0f, 0.08f}, 0.002f, 1000, 10);  // 8 cm: too short
  add_line(samples, {6.0f, 0.0f}, {6.0f, 0.5f}, 0.005f, 2000, 1);    // one scan only
  EXPECT_TRUE(fit_objects(samples, options).empty());
}

TEST(FitObjects, DeterministicForEqualInput) {
  std::vector<SurfaceSample> samples;
  add_line(samples, {0.0f, 0.0f}, {1.0f, 0.3f}, 0.003f, 0, 7, 0.01f);
  add_line(samples, {2.0f, 1.0f}, {2.5f, 2.0f}, 0.003f, 50, 7, 0.01f);
  const auto a = fit_objects(samples, PostFilterOptions{});
  const auto b = fit_objects(samples, PostFilterOptions{});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].segment.first, b[i].segment.first);
    EXPECT_EQ(a[i].segment.last, b[i].segment.last);
  }
}

using testing::segment;

TEST(SameObject, CollinearOverlappingOrCloseButNotParallelOrFar) {
  const PostFilterOptions options;  // 5 deg, 5 cm, 15 cm
  EXPECT_TRUE(same_object(segment({0, 0}, {1, 0}), segment({0.5f, 0.01f}, {1.5f, 0.01f}), options));
  EXPECT_TRUE(same_object(segment({0, 0}, {1, 0}), segment({1.5f, 0}, {1.1f, 0}), options));
  EXPECT_FALSE(same_object(segment({0, 0}, {1, 0}), segment({1.2f, 0}, {2, 0}), options));
  EXPECT_FALSE(same_object(segment({0, 0}, {1, 0}), segment({0, 0.1f}, {1, 0.1f}), options));
  EXPECT_FALSE(same_object(segment({0, 0}, {1, 0}), segment({0.5f, -0.3f}, {0.6f, 0.3f}), options));
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
