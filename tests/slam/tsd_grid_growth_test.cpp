// The map without edges (issue 14): the TSD grid grows wherever the robot goes, negative cell
// indices included, and a memory cap refuses only what it counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "slam/occupancy_export.hpp"
#include "slam/tsd_grid.hpp"
#include "slam/tsd_slam2d.hpp"
#include "tests/slam/synthetic_room.hpp"

namespace refmap::slam {
namespace {

using testing::Wall;

constexpr std::size_t kTileBytes = 32 * 32 * sizeof(TsdCell);

std::vector<Wall> shifted(std::vector<Wall> walls, const Eigen::Vector2d& by) {
  for (Wall& w : walls) {
    w.a += by;
    w.b += by;
  }
  return walls;
}

// The zero crossing of the field along the wall normal n (towards the side it was seen from)
// lies within `tolerance` of p: known and positive in front, known and not positive behind.
::testing::AssertionResult surface_at(const TsdGrid& g, const Eigen::Vector2d& p,
                                      const Eigen::Vector2d& n, double tolerance) {
  const auto value = [&](double s) {
    const Eigen::Vector2f w = (p + s * n).cast<float>();
    const Eigen::Vector2f c = g.to_grid(w);
    const TsdCell* cell = g.cell(floor_to_int(c.x()), floor_to_int(c.y()));
    return cell != nullptr && cell->weight > 0.0f ? std::optional<float>(cell->tsd) : std::nullopt;
  };
  const auto front = value(tolerance), back = value(-tolerance);
  if (front && back && *front > 0.0f && *back <= 0.0f) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "no surface at (" << p.x() << ", " << p.y() << "): front "
                                       << (front ? std::to_string(*front) : "unknown") << ", back "
                                       << (back ? std::to_string(*back) : "unknown");
}

TEST(TsdGridGrowth, ScansFarOutsideTheFirstTileAreMappedWhereTheyAre) {
  TsdGrid g;  // the initial extent is +-25.6 m
  const BeamGeometry beams;
  // The 10 m x 7 m room (x in [-4, 6], y in [-3, 4]) 500 m east and far to the south-west.
  for (const Eigen::Vector2d& at :
       {Eigen::Vector2d(500.0, 20.0), Eigen::Vector2d(-500.0, -320.0)}) {
    const auto walls = shifted(testing::room(), at);
    const Pose2 pose{at.x(), at.y(), 0.3};
    for (int k = 0; k < 3; ++k)
      g.push(testing::scan(walls, pose, beams), pose, beams.angle_increment);
    EXPECT_TRUE(surface_at(g, at + Eigen::Vector2d(6.0, 0.5), {-1.0, 0.0}, 0.04));   // east wall
    EXPECT_TRUE(surface_at(g, at + Eigen::Vector2d(0.5, -3.0), {0.0, 1.0}, 0.04));   // south wall
    EXPECT_TRUE(surface_at(g, at + Eigen::Vector2d(-1.0, 4.0), {0.0, -1.0}, 0.04));  // north wall
  }
  EXPECT_EQ(g.refused_cells(), 0U);
  // Both rooms lie in the explored extent, which spans the two places.
  const auto e = g.explored_extent_m();
  ASSERT_TRUE(e);
  EXPECT_LE((*e)[0], -504.0f);
  EXPECT_LE((*e)[1], -323.0f);
  EXPECT_GE((*e)[2], 506.0f);
  EXPECT_GE((*e)[3], 24.0f);
  // Memory follows the area seen, not the 1 km x 345 m box around it: the tiles, the blocks of
  // 32 x 32 tile pointers they sit in (at most 8 of 25.6 m for two 10 m rooms), and a block table
  // of 8 bytes per 25.6 m x 25.6 m of the box (40 x 14 blocks here).
  const std::size_t block_bytes = 32 * 32 * sizeof(void*);
  EXPECT_LE(g.memory_bytes(),
            g.allocated_tiles() * kTileBytes + 8 * block_bytes + 41 * 15 * sizeof(void*));
  // A dense map of that box at 2.5 cm would be 40,000 x 13,800 cells (4.4 GB).
  EXPECT_LT(g.memory_bytes(), 4U << 20);
}

// A loop of corridors, 123 m x 43 m outside, 3 m wide, with pillars every 4 m along the outer
// walls (so that no stretch is a featureless corridor); the robot goes round the centre line.
struct CorridorLoop {
  static constexpr double kLength = 120.0, kWidth = 40.0, kHalf = 1.5;
  std::vector<Wall> walls;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> samples;  // wall point, normal

  CorridorLoop() {
    const double x0 = -kHalf, y0 = -kHalf, x1 = kLength + kHalf, y1 = kWidth + kHalf;
    const double ix0 = kHalf, iy0 = kHalf, ix1 = kLength - kHalf, iy1 = kWidth - kHalf;
    walls = {{{x0, y0}, {x1, y0}},     {{x1, y0}, {x1, y1}},     {{x1, y1}, {x0, y1}},
             {{x0, y1}, {x0, y0}},     {{ix0, iy0}, {ix1, iy0}}, {{ix1, iy0}, {ix1, iy1}},
             {{ix1, iy1}, {ix0, iy1}}, {{ix0, iy1}, {ix0, iy0}}};
    // A pillar 0.3 m deep, 0.4 m wide on the outer wall at s (m) along it, inward normal n.
    const auto pillar = [&](const Eigen::Vector2d& at, const Eigen::Vector2d& u,
                            const Eigen::Vector2d& n) {
      const Eigen::Vector2d a = at - 0.2 * u, b = at + 0.2 * u;
      walls.push_back({a, a + 0.3 * n});
      walls.push_back({a + 0.3 * n, b + 0.3 * n});
      walls.push_back({b + 0.3 * n, b});
    };
    for (double s = 2.0; s < kLength - 1.0; s += 4.0) {
      pillar({s, y0}, {1, 0}, {0, 1});
      pillar({s, y1}, {1, 0}, {0, -1});
    }
    for (double s = 2.0; s < kWidth - 1.0; s += 4.0) {
      pillar({x0, s}, {0, 1}, {1, 0});
      pillar({x1, s}, {0, 1}, {-1, 0});
    }
    // Wall points halfway between pillars (outer) and every 2 m (inner), with the normal into
    // the corridor.
    for (double s = 4.0; s < kLength - 2.0; s += 4.0) {
      samples.push_back({{s, y0}, {0, 1}});
      samples.push_back({{s, y1}, {0, -1}});
      samples.push_back({{s, iy0}, {0, -1}});
      samples.push_back({{s, iy1}, {0, 1}});
    }
    for (double s = 4.0; s < kWidth - 2.0; s += 4.0) {
      samples.push_back({{x0, s}, {1, 0}});
      samples.push_back({{x1, s}, {-1, 0}});
      samples.push_back({{ix0, s}, {-1, 0}});
      samples.push_back({{ix1, s}, {1, 0}});
    }
  }

  // The centre line anticlockwise from the origin, 10 cm a scan, turning 6 degrees a scan at
  // each corner.
  std::vector<Pose2> path() const {
    std::vector<Pose2> poses;
    const std::array<Eigen::Vector2d, 4> corners{
        {{0, 0}, {kLength, 0}, {kLength, kWidth}, {0, kWidth}}};
    for (int leg = 0; leg < 4; ++leg) {
      const Eigen::Vector2d a = corners[static_cast<std::size_t>(leg)];
      const Eigen::Vector2d b = corners[static_cast<std::size_t>((leg + 1) % 4)];
      const double yaw = leg * std::numbers::pi / 2.0;
      const int steps = static_cast<int>(std::lround((b - a).norm() / 0.1));
      for (int k = 0; k < steps; ++k) {
        const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / steps);
        poses.push_back({p.x(), p.y(), wrap_angle(yaw)});
      }
      for (int k = 0; k < 15; ++k)
        poses.push_back({b.x(), b.y(), wrap_angle(yaw + (k + 1) * std::numbers::pi / 30.0)});
    }
    return poses;
  }
};

// The grid alone, fed the true poses (the registration's own accuracy over such a building is
// issue 14's other part): every wall is where it is, none lost at the old map's edges.
TEST(TsdGridGrowth, ACorridorLoopLargerThanTheOldMapIsMappedWithoutLoss) {
  const CorridorLoop building;
  const BeamGeometry beams;
  TsdGrid g;
  const std::vector<Pose2> path = building.path();
  for (std::size_t k = 0; k < path.size(); k += 3) {  // 30 cm apart, 18 degrees in the turns
    g.push(testing::scan(building.walls, path[k], beams), path[k], beams.angle_increment);
  }
  EXPECT_EQ(g.refused_cells(), 0U);
  // 123 m x 43 m: more than twice the old 51.2 m map's side, from x = -1.5 m and y = -1.5 m.
  const auto e = g.explored_extent_m();
  ASSERT_TRUE(e);
  EXPECT_LE((*e)[0], -1.5f);
  EXPECT_LE((*e)[1], -1.5f);
  EXPECT_GE((*e)[2], 121.5f);
  EXPECT_GE((*e)[3], 41.5f);
  int missing = 0;
  for (const auto& [p, n] : building.samples) {
    const auto found = surface_at(g, p, n, 0.06);
    if (!found) ++missing;
    EXPECT_TRUE(found);
  }
  EXPECT_EQ(missing, 0) << "of " << building.samples.size() << " wall points";
}

TEST(TsdGridGrowth, ExportOfNegativeCellsPutsTheOriginAtTheirCorner) {
  TsdGridOptions o;
  o.tile_exp = 2;
  o.cell_size = 0.5f;
  o.origin = {0.0f, 0.0f};
  TsdGrid g(o);
  *g.mutable_cell(-10, -4) = {0.5f, 1.0f};  // free, the lowest-left known cell
  *g.mutable_cell(-9, -4) = {-0.2f, 1.0f};  // occupied (next to free)
  *g.mutable_cell(3, 2) = {0.8f, 1.0f};     // free, the highest-right known cell
  const OccupancyGrid m = to_occupancy(g);
  EXPECT_EQ(m.width, 14);
  EXPECT_EQ(m.height, 7);
  EXPECT_FLOAT_EQ(m.origin.x(), -5.0f);
  EXPECT_FLOAT_EQ(m.origin.y(), -2.0f);
  EXPECT_EQ(m.at(0, 0), Occupancy::kFree);
  EXPECT_EQ(m.at(1, 0), Occupancy::kOccupied);
  EXPECT_EQ(m.at(13, 6), Occupancy::kFree);
  const std::string yaml = to_map_yaml(m, "map.pgm");
  EXPECT_NE(yaml.find("origin: [-5, -2, 0.0]"), std::string::npos) << yaml;
}

TEST(TsdGridGrowth, TheMemoryCapRefusesOnlyWhatItCounts) {
  const BeamGeometry beams;
  const auto walls = testing::room();
  const std::vector<Eigen::Vector2f> scan = testing::scan(walls, {}, beams);
  TsdGrid free_grid;
  free_grid.push(scan, {}, beams.angle_increment);
  ASSERT_EQ(free_grid.refused_cells(), 0U);
  TsdGridOptions capped_options;
  capped_options.max_bytes = free_grid.memory_bytes() / 2;
  TsdGrid capped(capped_options);
  capped.push(scan, {}, beams.angle_increment);
  EXPECT_LE(capped.memory_bytes(), capped_options.max_bytes);
  EXPECT_LT(capped.allocated_tiles(), free_grid.allocated_tiles());
  EXPECT_GT(capped.refused_cells(), 0U);
  // Every cell known in the free grid is either the same in the capped one or in a refused
  // tile; each refused cell was at least one refused update.
  std::uint64_t lost = 0;
  int differing = 0;
  free_grid.for_each_tile([&](int tx, int ty, const TsdCell* tile) {
    const TsdCell* kept = capped.tile(tx, ty);
    for (int i = 0; i < 32 * 32; ++i) {
      if (tile[i].weight <= 0.0f) continue;
      if (kept == nullptr) {
        ++lost;
      } else if (kept[i].tsd != tile[i].tsd || kept[i].weight != tile[i].weight) {
        ++differing;
      }
    }
  });
  EXPECT_GT(lost, 0U);
  EXPECT_GE(capped.refused_cells(), lost);
  EXPECT_EQ(differing, 0);
}

}  // namespace
}  // namespace refmap::slam
