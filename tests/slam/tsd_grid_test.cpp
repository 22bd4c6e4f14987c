#include "slam/tsd_grid.hpp"

#include "slam/occupancy_export.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace refmap::slam {
namespace {

// One beam along +x from the origin; the default grid has cell centres at k * 2.5 cm + 1.25 cm.
const TsdCell& cell_at(const TsdGrid& g, float x, float y) {
  const Eigen::Vector2f c = g.to_grid({x, y});
  const TsdCell* cell =
      g.cell(static_cast<int>(std::floor(c.x())), static_cast<int>(std::floor(c.y())));
  EXPECT_NE(cell, nullptr);
  static const TsdCell kNone{};
  return cell ? *cell : kNone;
}

float expected_tsd(float range, float x, float y, float rho) {
  return std::min((range - std::hypot(x, y)) / rho, 1.0f);
}

TEST(TsdGrid, PartitionsAreAllocatedOnFirstTouch) {
  TsdGrid g;
  EXPECT_EQ(g.allocated_tiles(), 0U);
  EXPECT_EQ(g.memory_bytes(), 4 * sizeof(void*));  // the 2 x 2 block table of the initial 51.2 m
  EXPECT_EQ(g.cell(1000, 1000), nullptr);
  EXPECT_EQ(g.cell(-70000, 90000), nullptr);
  const std::vector<Eigen::Vector2f> pts{{2.0f, 0.0f}};
  g.push(pts, {});
  // A 2.25 m beam crosses 2.25 / 0.8 = 3 partitions of 0.8 m.
  EXPECT_GE(g.allocated_tiles(), 3U);
  EXPECT_LE(g.allocated_tiles(), 4U);
}

TEST(TsdGrid, OnePushGivesTruncatedDistanceAndWeight) {
  TsdGrid g;
  const std::vector<Eigen::Vector2f> pts{{2.0f, 0.0f}};
  g.push(pts, {});
  const float rho = g.truncation();
  EXPECT_FLOAT_EQ(rho, 0.25f);
  // No neighbouring end points: incidence factor = its floor; range factor 1 / (1 + 2 / 10).
  const float w = 0.15f / 1.2f;
  const TsdCell& front = cell_at(g, 1.9125f, 0.0125f);
  EXPECT_NEAR(front.tsd, expected_tsd(2.0f, 1.9125f, 0.0125f, rho), 1e-4f);
  EXPECT_NEAR(front.weight, w, 1e-5f);
  EXPECT_FLOAT_EQ(cell_at(g, 1.0125f, 0.0125f).tsd, 1.0f);  // free space
  EXPECT_NEAR(cell_at(g, 1.0125f, 0.0125f).weight, w, 1e-5f);
  // Behind: eq. 4.34 weight exp(-sigma (d + noise)^2), sigma = ln 100 / (rho - noise)^2.
  const TsdCell& behind = cell_at(g, 2.1125f, 0.0125f);
  const float d = 2.0f - std::hypot(2.1125f, 0.0125f);
  const float sigma = std::log(100.0f) / (0.2f * 0.2f);
  EXPECT_NEAR(behind.tsd, d / rho, 1e-4f);
  EXPECT_NEAR(behind.weight, w * std::exp(-sigma * (d + 0.05f) * (d + 0.05f)), 1e-5f);
  EXPECT_EQ(cell_at(g, 2.3125f, 0.0125f).weight, 0.0f);  // beyond rho: untouched
}

TEST(TsdGrid, PushesAreAveragedByWeight) {
  TsdGrid g;
  const std::vector<Eigen::Vector2f> a{{2.0f, 0.0f}}, b{{2.05f, 0.0f}};
  g.push(a, {});
  g.push(b, {});
  const float rho = g.truncation();
  const float wa = 0.15f / (1.0f + 2.0f / 10.0f), wb = 0.15f / (1.0f + 2.05f / 10.0f);
  const float x = 1.9125f, y = 0.0125f;
  const float expected =
      (expected_tsd(2.0f, x, y, rho) * wa + expected_tsd(2.05f, x, y, rho) * wb) / (wa + wb);
  EXPECT_NEAR(cell_at(g, x, y).tsd, expected, 1e-4f);
  EXPECT_NEAR(cell_at(g, x, y).weight, wa + wb, 1e-5f);
}

TEST(TsdGrid, WeightIsCappedSoAMovedObjectFades) {
  TsdGridOptions o;
  o.max_weight = 2.0f;
  TsdGrid g(o);
  std::vector<Eigen::Vector2f> wall;
  for (int i = -20; i <= 20; ++i) wall.emplace_back(2.0f, 0.01f * static_cast<float>(i));
  for (int k = 0; k < 30; ++k) g.push(wall, {});
  EXPECT_LT(cell_at(g, 2.0125f, 0.0125f).tsd, 0.0f);
  EXPECT_LE(cell_at(g, 2.0125f, 0.0125f).weight, 2.0f);
  // The object moves away: the beams now reach 4 m, passing through its old place.
  std::vector<Eigen::Vector2f> far;
  for (int i = -20; i <= 20; ++i) far.emplace_back(4.0f, 0.02f * static_cast<float>(i));
  int pushes = 0;
  while (cell_at(g, 2.0125f, 0.0125f).tsd <= 0.0f && pushes < 100) {
    g.push(far, {});
    ++pushes;
  }
  EXPECT_LT(pushes, 40);
  EXPECT_GT(cell_at(g, 2.0125f, 0.0125f).tsd, 0.0f);
}

TEST(TsdGrid, SubRaysFillTheBandBetweenFarBeams) {
  // Two beams 1 deg apart at 5 m are 8.7 cm apart: the band between them is written too.
  TsdGrid g;
  const float inc = 0.0174533f;
  const std::vector<Eigen::Vector2f> pts{{5.0f, 0.0f},
                                         {5.0f * std::cos(inc), 5.0f * std::sin(inc)}};
  g.push(pts, {}, inc);
  EXPECT_GT(cell_at(g, 4.9625f, 0.0375f).weight, 0.0f);
  EXPECT_GT(cell_at(g, 4.9625f, 0.0625f).weight, 0.0f);
}

// A wall of no thickness at x = 2 (a partition, or the simulator's walls) seen from both sides:
// each side's band behind the surface reaches into the space the other side sees as free.
// Occupied cells of the export near |y| <= 0.4 m: the signed x offset of each from the wall.
std::vector<float> occupied_offsets_of_a_partition(bool keep_free) {
  TsdGridOptions o;
  o.keep_free_behind_surface = keep_free;
  TsdGrid g(o);
  std::vector<Eigen::Vector2f> from_left, from_right;  // sensors at (0, 0) yaw 0 and (4, 0) yaw pi
  for (int i = -60; i <= 60; ++i) {
    const float y = 0.01f * static_cast<float>(i);
    from_left.emplace_back(2.0f, y);
    from_right.emplace_back(2.0f, -y);
  }
  const Pose2 left{0.0, 0.0, 0.0}, right{4.0, 0.0, 3.14159265358979};
  // Left, then right, then left again: the order of a robot driving along a corridor, into the
  // room behind its wall and back.
  for (int k = 0; k < 40; ++k) g.push(from_left, left, 0.00436f);
  for (int k = 0; k < 40; ++k) g.push(from_right, right, 0.00436f);
  for (int k = 0; k < 40; ++k) g.push(from_left, left, 0.00436f);
  const OccupancyGrid map = to_occupancy(g);
  std::vector<float> offsets;
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      if (map.at(x, y) != Occupancy::kOccupied) continue;
      const float cy = map.origin.y() + (static_cast<float>(y) + 0.5f) * map.resolution;
      if (std::abs(cy) > 0.4f) continue;  // the wall's ends are seen at grazing angles
      offsets.push_back(map.origin.x() + (static_cast<float>(x) + 0.5f) * map.resolution - 2.0f);
    }
  }
  return offsets;
}

TEST(TsdGrid, AWallSeenFromBothSidesIsOneSurfaceAndNothingElse) {
  const std::vector<float> offsets = occupied_offsets_of_a_partition(true);
  for (float d : offsets) EXPECT_LE(std::abs(d), 0.05f) << "occupied cell " << d << " m off the wall";
  // 33 rows of |y| <= 0.4 m, the wall in each.
  EXPECT_GE(offsets.size(), 33U);
  // Without the rule the last side's band overwrites the other side's free space and the
  // export finds surfaces inside the band, up to rho = 25 cm off the wall.
  const std::vector<float> old = occupied_offsets_of_a_partition(false);
  EXPECT_GT(std::count_if(old.begin(), old.end(), [](float d) { return std::abs(d) > 0.05f; }), 10);
}

TEST(TsdGrid, InterpolationAndNormalOfAWall) {
  TsdGrid g;
  std::vector<Eigen::Vector2f> wall;
  for (int i = -100; i <= 100; ++i) wall.emplace_back(2.0f, 0.01f * static_cast<float>(i));
  g.push(wall, {});
  const auto v = g.interpolate({1.95f, 0.1f});
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(*v, 0.05f / 0.25f, 0.02f);
  const auto n = g.normal({2.0f, 0.1f});
  ASSERT_TRUE(n.has_value());
  EXPECT_NEAR(n->x(), -1.0f, 0.02f);
  EXPECT_NEAR(n->y(), 0.0f, 0.05f);
  EXPECT_FALSE(g.interpolate({10.0f, 10.0f}).has_value());
}

}  // namespace
}  // namespace refmap::slam
