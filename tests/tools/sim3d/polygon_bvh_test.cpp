// Ray-polygon intersection against hand-computed answers, and the BVH against brute force.
#include "tools/sim/world3d/polygon_bvh.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tools/sim/rng.hpp"

namespace refmap::sim3d {
namespace {

// The square x = 2, -1 <= y, z <= 1.
Polygon unit_wall() { return make_polygon({{2, -1, -1}, {2, 1, -1}, {2, 1, 1}, {2, -1, 1}}, 0, 0); }

TEST(PolygonIntersection, NormalAndObliqueHitsAtTheirGeometricDistance) {
  const Polygon p = unit_wall();
  EXPECT_NEAR(std::abs(p.normal.x), 1.0, 1e-12);
  const auto head_on = intersect(p, {0, 0, 0}, {1, 0, 0}, 10.0);
  ASSERT_TRUE(head_on);
  EXPECT_NEAR(*head_on, 2.0, 1e-12);
  // Towards (2, 0.5, 0.5): |(2, 0.5, 0.5)| = sqrt(4.5).
  const auto oblique = intersect(p, {0, 0, 0}, normalized({2, 0.5, 0.5}), 10.0);
  ASSERT_TRUE(oblique);
  EXPECT_NEAR(*oblique, std::sqrt(4.5), 1e-12);
  // From the other side (two-sided).
  const auto back = intersect(p, {5, 0.2, -0.3}, {-1, 0, 0}, 10.0);
  ASSERT_TRUE(back);
  EXPECT_NEAR(*back, 3.0, 1e-12);
}

TEST(PolygonIntersection, MissesOutsideBehindParallelAndBeyondRange) {
  const Polygon p = unit_wall();
  EXPECT_FALSE(intersect(p, {0, 0, 0}, normalized({2, 1.5, 0}), 10.0));   // y = 1.5 > 1
  EXPECT_FALSE(intersect(p, {0, 0, 0}, normalized({2, 0, -1.2}), 10.0));  // z = -1.2
  EXPECT_FALSE(intersect(p, {0, 0, 0}, {-1, 0, 0}, 10.0));                // behind
  EXPECT_FALSE(intersect(p, {0, 0, 0}, {0, 1, 0}, 10.0));                 // parallel
  EXPECT_FALSE(intersect(p, {0, 0, 0}, {1, 0, 0}, 1.99));                 // too far
}

TEST(PolygonIntersection, TriangleAndTiltedQuad) {
  // Triangle in z = 1 with corners (0,0), (2,0), (0,2): (0.5, 0.5) inside, (1.2, 1.2) outside.
  const Polygon tri = make_polygon({{0, 0, 1}, {2, 0, 1}, {0, 2, 1}}, 0, 0);
  const auto in = intersect(tri, {0.5, 0.5, 0}, {0, 0, 1}, 5.0);
  ASSERT_TRUE(in);
  EXPECT_NEAR(*in, 1.0, 1e-12);
  EXPECT_FALSE(intersect(tri, {1.2, 1.2, 0}, {0, 0, 1}, 5.0));
  // A quad in the plane x + z = 2 (45 degrees); the ray down the z axis from z = 5 meets it at
  // z = 2 - x = 2 at x = 0: t = 3.
  const Polygon tilted =
      make_polygon({{0.5, -1, 1.5}, {0.5, 1, 1.5}, {-0.5, 1, 2.5}, {-0.5, -1, 2.5}}, 0, 0);
  EXPECT_NEAR(std::abs(tilted.normal.x), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(std::abs(tilted.normal.z), std::sqrt(0.5), 1e-12);
  const auto hit = intersect(tilted, {0, 0, 5}, {0, 0, -1}, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(*hit, 3.0, 1e-12);
}

TEST(PolygonBvh, AgreesWithBruteForceOnRandomScenes) {
  sim::Rng rng(2024);
  auto u = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  std::vector<Polygon> polys;
  for (std::uint32_t i = 0; i < 300; ++i) {
    // Random rectangles: a centre, two orthogonal in-plane axes.
    const Vec3 c{u(-10, 10), u(-10, 10), u(-3, 3)};
    const Vec3 a = normalized({u(-1, 1), u(-1, 1), u(-1, 1)});
    const Vec3 b = normalized(cross(a, normalized({u(-1, 1), u(-1, 1), u(-1, 1)})));
    const double w = u(0.1, 2), h = u(0.1, 2);
    polys.push_back(make_polygon(
        {c - w * a - h * b, c + w * a - h * b, c + w * a + h * b, c - w * a + h * b}, i, 0));
  }
  const PolygonBvh bvh(polys);
  int hits = 0;
  for (int r = 0; r < 3000; ++r) {
    const Vec3 o{u(-12, 12), u(-12, 12), u(-4, 4)};
    const Vec3 d = normalized({u(-1, 1), u(-1, 1), u(-1, 1)});
    const double t_max = u(1, 30);
    std::optional<PolygonHit> brute;
    for (std::uint32_t i = 0; i < polys.size(); ++i) {
      const auto t = intersect(polys[i], o, d, t_max);
      if (t && (!brute || *t < brute->t)) brute = PolygonHit{*t, i};
    }
    const auto fast = bvh.first_hit(o, d, t_max);
    ASSERT_EQ(static_cast<bool>(fast), static_cast<bool>(brute)) << "ray " << r;
    if (!fast) continue;
    ++hits;
    EXPECT_EQ(fast->polygon, brute->polygon) << "ray " << r;
    EXPECT_DOUBLE_EQ(fast->t, brute->t);
    // Skipping the first hit gives brute force's second.
    std::optional<PolygonHit> second;
    for (std::uint32_t i = 0; i < polys.size(); ++i) {
      if (i == brute->polygon) continue;
      const auto t = intersect(polys[i], o, d, t_max);
      if (t && (!second || *t < second->t)) second = PolygonHit{*t, i};
    }
    const auto skipped = bvh.first_hit(o, d, t_max, brute->polygon);
    ASSERT_EQ(static_cast<bool>(skipped), static_cast<bool>(second));
    if (skipped) {
      EXPECT_EQ(skipped->polygon, second->polygon);
    }
  }
  EXPECT_GT(hits, 300);  // the comparison is not vacuous
}

TEST(PolygonBvh, AxisAlignedRaysThroughFlatBoxes) {
  // Flat (zero-thickness) boxes and rays with zero direction components: the slab test's
  // infinities must not lose hits.
  const PolygonBvh bvh({make_polygon({{0, 0, 3}, {1, 0, 3}, {1, 1, 3}, {0, 1, 3}}, 0, 0),
                        make_polygon({{4, 0, 0}, {4, 1, 0}, {4, 1, 1}, {4, 0, 1}}, 1, 0)});
  const auto up = bvh.first_hit({0.5, 0.5, 0}, {0, 0, 1}, 10.0);
  ASSERT_TRUE(up);
  EXPECT_EQ(up->polygon, 0u);
  EXPECT_NEAR(up->t, 3.0, 1e-12);
  const auto east = bvh.first_hit({0, 0.5, 0.5}, {1, 0, 0}, 10.0);
  ASSERT_TRUE(east);
  EXPECT_EQ(east->polygon, 1u);
  EXPECT_NEAR(east->t, 4.0, 1e-12);
  EXPECT_FALSE(bvh.first_hit({0, 2, 0.5}, {1, 0, 0}, 10.0));
}

}  // namespace
}  // namespace refmap::sim3d
