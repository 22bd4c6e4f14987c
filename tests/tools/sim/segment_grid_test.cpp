#include "tools/sim/segment_grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tools/sim/rng.hpp"

namespace refmap::sim {
namespace {

Segment make_segment(Vec2 a, Vec2 b) {
  const Vec2 e = b - a;
  const double len = norm(e);
  return {a, b, {-e.y / len, e.x / len}, 0, 0};
}

TEST(SegmentGrid, IntersectHandlesEndsParallelAndBehind) {
  const Segment s = make_segment({1.0, -1.0}, {1.0, 1.0});
  EXPECT_NEAR(*intersect({0, 0}, {1, 0}, s, 0.0), 1.0, 1e-12);
  EXPECT_TRUE(intersect({0, 1}, {1, 0}, s, 0.0).has_value());   // end point counts
  EXPECT_FALSE(intersect({0, 0}, {0, 1}, s, 0.0).has_value());  // parallel
  EXPECT_FALSE(intersect({2, 0}, {1, 0}, s, 0.0).has_value());  // behind the origin
}

TEST(SegmentGrid, AgreesWithBruteForceOnRandomRays) {
  Rng rng(3);
  std::vector<Segment> segs;
  for (int i = 0; i < 200; ++i) {
    const Vec2 a{rng.uniform() * 20.0 - 10.0, rng.uniform() * 16.0 - 8.0};
    const double ang = rng.uniform() * 2.0 * std::numbers::pi;
    const double len = 0.05 + rng.uniform() * 3.0;
    segs.push_back(make_segment(a, a + len * Vec2{std::cos(ang), std::sin(ang)}));
  }
  // Axis-aligned ones too (the traversal's special cases).
  segs.push_back(make_segment({-12, -9}, {12, -9}));
  segs.push_back(make_segment({12, -9}, {12, 9}));
  const SegmentGrid grid(segs);
  for (int i = 0; i < 20000; ++i) {
    const Vec2 o{rng.uniform() * 30.0 - 15.0, rng.uniform() * 24.0 - 12.0};
    double ang = rng.uniform() * 2.0 * std::numbers::pi;
    if (i % 10 == 0) ang = (i / 10 % 4) * std::numbers::pi / 2.0;
    const Vec2 d{std::cos(ang), std::sin(ang)};
    const double t_max = 1.0 + rng.uniform() * 40.0;
    const auto fast = grid.first_hit(o, d, t_max);
    const auto slow = grid.first_hit_brute_force(o, d, t_max);
    ASSERT_EQ(fast.has_value(), slow.has_value()) << i;
    if (fast) {
      EXPECT_NEAR(fast->t, slow->t, 1e-9) << i;
    }
  }
}

TEST(SegmentGrid, SkipIgnoresTheSurfaceTheRayLeaves) {
  const SegmentGrid grid({make_segment({1, -1}, {1, 1}), make_segment({3, -1}, {3, 1})});
  const auto hit = grid.first_hit({1, 0}, {1, 0}, 10.0, 0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->segment, 1U);
  EXPECT_NEAR(hit->t, 2.0, 1e-12);
}

}  // namespace
}  // namespace refmap::sim
