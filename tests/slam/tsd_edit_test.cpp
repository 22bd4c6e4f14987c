#include "slam/tsd_edit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "slam/occupancy_export.hpp"
#include "slam/raycast.hpp"

namespace refmap::slam {
namespace {

// A straight wall x = wall_x (|y| <= 1 m) seen from the origin, pushed `times` times.
TsdGrid grid_with_wall(float wall_x, int times) {
  TsdGrid g;
  const BeamGeometry beams{-0.45f, 0.0043633f, 207, 30.0f};
  std::vector<Eigen::Vector2f> pts;
  for (int i = 0; i < beams.count; ++i) {
    const float a = beams.angle(i);
    pts.emplace_back(wall_x, wall_x * std::tan(a));
  }
  for (int k = 0; k < times; ++k) g.push(pts, {}, beams.angle_increment);
  return g;
}

// Positive-to-non-positive transitions of the known cells met along a ray, one cell a step.
int crossings(const TsdGrid& g, Eigen::Vector2f from, Eigen::Vector2f dir, float length) {
  int n = 0;
  float prev = std::nanf("");
  for (float t = 0.0f; t < length; t += 0.5f * g.cell_size()) {
    const Eigen::Vector2f c = g.to_grid(from + t * dir);
    const TsdCell* cell =
        g.cell(static_cast<int>(std::floor(c.x())), static_cast<int>(std::floor(c.y())));
    if (cell == nullptr || cell->weight <= 0.0f) {
      prev = std::nanf("");
      continue;
    }
    if (prev > 0.0f && cell->tsd <= 0.0f) ++n;
    prev = cell->tsd;
  }
  return n;
}

const BeamGeometry kFan{-0.2f, 0.02f, 21, 10.0f};  // +-11.5 deg around +x

TEST(TsdEdit, ForcedSurfaceInFrontOfAnOldWallLeavesOneWall) {
  TsdGrid g = grid_with_wall(2.0f, 5);
  ASSERT_EQ(crossings(g, {0.0f, 0.1f}, {1.0f, 0.0f}, 3.0f), 1);
  // Figure 6.12: a surface inserted 15 cm in front of the old one, within its band.
  force_surface(g, {1.85f, -1.0f}, {1.85f, 1.0f}, {-1.0f, 0.0f});
  for (const float y : {-0.5f, 0.013f, 0.1f, 0.37f}) {
    EXPECT_EQ(crossings(g, {0.0f, y}, {1.0f, 0.0f}, 3.0f), 1) << "from the front, y " << y;
    EXPECT_LE(crossings(g, {3.0f, y}, {-1.0f, 0.0f}, 3.0f), 1) << "from behind, y " << y;
  }
  Model m;
  raycast(g, {}, kFan, {}, m);
  ASSERT_EQ(m.points.size(), 21U);
  for (std::size_t k = 0; k < m.points.size(); ++k) {
    EXPECT_NEAR(m.points[k].x(), 1.85f, 0.01f);
    EXPECT_NEAR(m.normals[k].x(), -1.0f, 0.02f);
  }
  // The occupancy export shows the new wall only: nothing occupied at the old one.
  const OccupancyGrid occ = to_occupancy(g);
  int old_wall = 0, new_wall = 0;
  for (int y = 0; y < occ.height; ++y) {
    for (int x = 0; x < occ.width; ++x) {
      if (occ.at(x, y) != Occupancy::kOccupied) continue;
      const float wx = occ.origin.x() + (static_cast<float>(x) + 0.5f) * occ.resolution;
      const float wy = occ.origin.y() + (static_cast<float>(y) + 0.5f) * occ.resolution;
      if (std::abs(wy) > 0.8f) continue;  // beyond the edited segment the old wall remains
      (wx > 1.95f ? old_wall : new_wall)++;
    }
  }
  EXPECT_EQ(old_wall, 0);
  EXPECT_GT(new_wall, 50);
}

// remnants_after_band: the remnants wait for the final band. Where it stays as forced (no
// surface measured in it) they are cleared as at once; where the band is negative at its edge
// (a surface measured inside it, written back after the force) they are its inside and stay.
TEST(TsdEdit, RemnantsAfterTheBandAreClearedUnlessTheBandJoinsThem) {
  ForcedSurface pane{{1.85f, -1.0f}, {1.85f, 1.0f}, {-1.0f, 0.0f}, {}};
  pane.options.remnants_after_band = true;
  const auto cell_at = [](TsdGrid& g, float x, float y) {
    const Eigen::Vector2f c = g.to_grid({x, y});
    return g.mutable_cell(floor_to_int(c.x()), floor_to_int(c.y()));
  };
  for (const bool joined : {false, true}) {
    SCOPED_TRACE(joined ? "joined" : "as forced");
    TsdGrid g = grid_with_wall(2.0f, 5);
    std::vector<Eigen::Vector2i> remnants;
    force_surface(g, pane, remnants);
    ASSERT_FALSE(remnants.empty());
    // Not cleared yet: the old wall's tail just past the band's edge, 25 cm behind the pane.
    const TsdCell* inside = cell_at(g, 2.11f, 0.1f);
    EXPECT_GT(inside->weight, 0.0f);
    EXPECT_LT(inside->tsd, 0.0f);
    // The band's last cell behind the pane, as a surface measured in the band would leave it.
    if (joined) cell_at(g, 2.09f, 0.1f)->tsd = -0.5f;
    const std::size_t cleared = clear_unjoined_remnants(g, pane, remnants);
    if (joined) {
      EXPECT_LT(cleared, remnants.size());
      EXPECT_GT(inside->weight, 0.0f) << "the inside of what the band measured";
    } else {
      EXPECT_EQ(cleared, remnants.size());
      EXPECT_EQ(inside->weight, 0.0f);
      EXPECT_EQ(crossings(g, {0.0f, 0.1f}, {1.0f, 0.0f}, 3.0f), 1) << "one wall, as at once";
    }
  }
}

TEST(TsdEdit, ForcedSurfaceOverFreeSpaceIsSeenFromBothSides) {
  TsdGrid g = grid_with_wall(4.0f, 3);                            // free space up to 4 m
  force_surface(g, {2.0f, -1.0f}, {2.0f, 1.0f}, {-1.0f, 0.0f});   // glass pane at x = 2
  EXPECT_EQ(crossings(g, {0.0f, 0.1f}, {1.0f, 0.0f}, 3.5f), 1);   // the pane (the wall at 4 m
  EXPECT_EQ(crossings(g, {0.0f, 0.1f}, {1.0f, 0.0f}, 5.0f), 2);   // behind it stays)
  EXPECT_EQ(crossings(g, {3.5f, 0.1f}, {-1.0f, 0.0f}, 3.5f), 1);  // the pane's back face
  Model m;
  raycast(g, {}, kFan, {}, m);
  ASSERT_EQ(m.points.size(), 21U);
  for (const auto& p : m.points) EXPECT_NEAR(p.x(), 2.0f, 0.01f);
}

// Occupied cells of the export inside a box (world, m).
int occupied_in(const OccupancyGrid& occ, Eigen::Vector2f lo, Eigen::Vector2f hi) {
  int n = 0;
  for (int y = 0; y < occ.height; ++y) {
    for (int x = 0; x < occ.width; ++x) {
      const Eigen::Vector2f w = occ.origin + Eigen::Vector2f(x + 0.5f, y + 0.5f) * occ.resolution;
      if (occ.at(x, y) == Occupancy::kOccupied && (w.array() >= lo.array()).all() &&
          (w.array() <= hi.array()).all())
        ++n;
    }
  }
  return n;
}

// A mirror 1 cm proud of a wall, |y| <= 0.5, forced in from its front. Two-sided, its back face
// (free space rising behind the core) meets the wall's band beside each end, and the export
// shows a stub of surface a band deep into the wall there; one-sided, the field behind the core
// falls on as the wall's own band does, and nothing shows behind the wall.
TEST(TsdEdit, AOneSidedSurfaceBeforeAWallDrawsNothingIntoTheWallBesideItsEnds) {
  const Eigen::Vector2f a{1.99f, -0.5f}, b{1.99f, 0.5f}, front{-1.0f, 0.0f};
  TsdGrid two_sided = grid_with_wall(2.0f, 5);
  force_surface(two_sided, a, b, front);
  EXPECT_GE(occupied_in(to_occupancy(two_sided), {2.06f, -0.6f}, {2.3f, 0.6f}), 4)
      << "the stubs at the ends";

  TsdGrid one_sided = grid_with_wall(2.0f, 5);
  ForceSurfaceOptions o;
  o.back_face = false;
  force_surface(one_sided, a, b, front, o);
  const OccupancyGrid occ = to_occupancy(one_sided);
  EXPECT_EQ(occupied_in(occ, {2.06f, -1.2f}, {2.5f, 1.2f}), 0);
  EXPECT_GE(occupied_in(occ, {1.95f, -0.45f}, {2.04f, 0.45f}), 36) << "the mirror, 0.9 m";
  for (const float y : {-0.45f, 0.0f, 0.3f}) {
    EXPECT_EQ(crossings(one_sided, {0.0f, y}, {1.0f, 0.0f}, 3.0f), 1) << "from the front, y " << y;
  }
  Model m;
  raycast(one_sided, {}, kFan, {}, m);
  ASSERT_EQ(m.points.size(), 21U);
  for (const auto& p : m.points) EXPECT_NEAR(p.x(), 1.99f, 0.01f);
}

TEST(TsdEdit, ClearRegionRemovesThePhantomBehindAMirror) {
  TsdGrid g = grid_with_wall(4.0f, 3);  // the "room" seen in a mirror at x = 2
  const std::vector<Eigen::Vector2f> behind{
      {2.0f, -2.0f}, {6.0f, -2.0f}, {6.0f, 2.0f}, {2.0f, 2.0f}};
  clear_region(g, behind);
  Model m;
  raycast(g, {}, kFan, {}, m);
  EXPECT_TRUE(m.points.empty());
  const Eigen::Vector2f c = g.to_grid({4.0f, 0.0f});
  EXPECT_EQ(g.cell(static_cast<int>(c.x()), static_cast<int>(c.y()))->weight, 0.0f);
  // Then the mirror surface itself: one wall, at the mirror.
  force_surface(g, {2.0f, -1.0f}, {2.0f, 1.0f}, {-1.0f, 0.0f});
  raycast(g, {}, kFan, {}, m);
  ASSERT_EQ(m.points.size(), 21U);
  for (const auto& p : m.points) EXPECT_NEAR(p.x(), 2.0f, 0.01f);
  EXPECT_EQ(crossings(g, {0.0f, 0.1f}, {1.0f, 0.0f}, 6.0f), 1);
}

TEST(TsdEdit, ClearToFree) {
  TsdGrid g = grid_with_wall(4.0f, 3);
  const std::vector<Eigen::Vector2f> box{{3.5f, -2.0f}, {5.0f, -2.0f}, {5.0f, 2.0f}, {3.5f, 2.0f}};
  clear_region(g, box, ClearTo::kFree);
  const Eigen::Vector2f c = g.to_grid({4.0f, 0.0f});
  const TsdCell* cell = g.cell(static_cast<int>(c.x()), static_cast<int>(c.y()));
  EXPECT_EQ(cell->tsd, 1.0f);
  EXPECT_EQ(cell->weight, g.options().max_weight);
  EXPECT_EQ(crossings(g, {0.0f, 0.1f}, {1.0f, 0.0f}, 6.0f), 0);
}

}  // namespace
}  // namespace refmap::slam
