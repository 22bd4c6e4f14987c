// Issue 15: a map update as cell changes, applied in slices between scans. The sliced result
// must be the edit itself (the grid edited directly is the oracle), and a cell SLAM wrote
// after the update was computed must keep SLAM's value, counted as a conflict.
#include "slam/map_delta.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "slam/beam_geometry.hpp"
#include "slam/tsd_edit.hpp"

namespace refmap::slam {
namespace {

// A straight wall x = wall_x (|y| <= ~1 m) seen from `from`, pushed `times` times.
void push_wall(TsdGrid& g, float wall_x, const Pose2& from, int times) {
  const BeamGeometry beams{-0.45f, 0.0043633f, 207, 30.0f};
  std::vector<Eigen::Vector2f> pts;
  for (int i = 0; i < beams.count; ++i) {
    const float d = wall_x - static_cast<float>(from.x);
    pts.emplace_back(d, d * std::tan(beams.angle(i)));
  }
  for (int k = 0; k < times; ++k) g.push(pts, from, beams.angle_increment);
}

bool same(const TsdCell* a, const TsdCell* b) {
  const bool ka = a && a->weight > 0.0f, kb = b && b->weight > 0.0f;
  if (!ka || !kb) return ka == kb;
  return a->tsd == b->tsd && a->weight == b->weight;
}

// The edit: a mirror's kind of update, a region reset to unknown and a surface forced in.
TsdGrid edited_copy(const TsdGrid& base) {
  TsdGrid g = base;
  const std::vector<Eigen::Vector2f> box = {{1.5f, 0.0f}, {4.0f, 0.0f}, {4.0f, 2.0f}, {1.5f, 2.0f}};
  clear_region(g, box);
  force_surface(g, {1.0f, -1.0f}, {1.0f, -0.2f}, {-1.0f, 0.0f});
  return g;
}

TEST(MapDelta, SlicesOfTheDiffRebuildTheEditCellForCell) {
  TsdGrid base;
  push_wall(base, 2.0f, Pose2{}, 3);
  const TsdGrid edited = edited_copy(base);
  const std::vector<CellChange> changes = diff(base, edited);
  ASSERT_GT(changes.size(), 200u);

  TsdGrid grid = base;
  constexpr std::size_t kBudget = 37;
  std::size_t next = 0, slices = 0, applied = 0;
  while (next < changes.size()) {
    const SliceResult r = apply_slice(grid, changes, next, kBudget);
    EXPECT_LE(r.next - next, kBudget);
    EXPECT_EQ(r.conflicts, 0u);
    next = r.next;
    applied += r.applied;
    ++slices;
  }
  EXPECT_EQ(slices, (changes.size() + kBudget - 1) / kBudget);
  const CellBox box = edited.allocated_bounds();
  std::size_t differing = 0;
  for (int iy = box.min_y; iy <= box.max_y; ++iy) {
    for (int ix = box.min_x; ix <= box.max_x; ++ix) {
      EXPECT_TRUE(same(grid.cell(ix, iy), edited.cell(ix, iy))) << ix << ", " << iy;
      if (!same(base.cell(ix, iy), edited.cell(ix, iy))) ++differing;
    }
  }
  EXPECT_EQ(changes.size(), differing);  // every changed cell, once
  EXPECT_EQ(applied, changes.size());
}

TEST(MapDelta, ACellSlamWroteSinceTheCopyKeepsSlamsValueAndIsCounted) {
  TsdGrid base;
  push_wall(base, 2.0f, Pose2{}, 3);
  const TsdGrid edited = edited_copy(base);
  const std::vector<CellChange> changes = diff(base, edited);
  // SLAM goes on while the update is computed: the wall seen again from 0.5 m further on.
  TsdGrid live = base;
  push_wall(live, 2.0f, Pose2{0.5, 0.0, 0.0}, 1);
  const TsdGrid before_apply = live;
  std::size_t moved = 0, moved_erased = 0;
  for (const CellChange& c : changes) {
    if (!same(before_apply.cell(c.ix, c.iy), base.cell(c.ix, c.iy))) {
      ++moved;
      if (c.after.weight <= 0.0f) ++moved_erased;
    }
  }
  ASSERT_GT(moved, 0u);
  ASSERT_GT(moved_erased, 0u);

  const SliceResult r = apply_slice(live, changes, 0, changes.size());
  EXPECT_EQ(r.next, changes.size());
  EXPECT_EQ(r.conflicts, moved);
  EXPECT_EQ(r.erase_conflicts, moved_erased);
  for (const CellChange& c : changes) {
    const bool slam_wrote = !same(before_apply.cell(c.ix, c.iy), base.cell(c.ix, c.iy));
    const TsdCell* expected = slam_wrote ? before_apply.cell(c.ix, c.iy) : edited.cell(c.ix, c.iy);
    EXPECT_TRUE(same(live.cell(c.ix, c.iy), expected)) << c.ix << ", " << c.iy;
  }
}

TEST(MapDelta, NoChangeGivesAnEmptyDiff) {
  TsdGrid base;
  push_wall(base, 2.0f, Pose2{}, 2);
  const TsdGrid copy = base;
  EXPECT_TRUE(diff(base, copy).empty());
  TsdGrid grid = base;
  const SliceResult r = apply_slice(grid, {}, 0, 100);
  EXPECT_EQ(r.next, 0u);
  EXPECT_EQ(r.applied, 0u);
}

}  // namespace
}  // namespace refmap::slam
