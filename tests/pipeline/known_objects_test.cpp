// pipeline/known_objects.hpp: what the SLAM thread keeps of the Post-Filter's objects between
// map updates (issue 15): the mirrors whose beams it does not map, the surfaces it forces again.
#include "pipeline/known_objects.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace refmap::pipeline {
namespace {

// A wall at x = 3 (|y| <= 1.2 m) seen from the origin: the beams cross x = 2 in free space.
void push_wall(slam::TsdGrid& grid, int times) {
  std::vector<Eigen::Vector2f> points;
  constexpr float kIncrement = 0.0043633f;
  for (int i = -80; i <= 80; ++i) points.emplace_back(3.0f, 3.0f * std::tan(i * kIncrement));
  for (int k = 0; k < times; ++k) grid.push(points, {}, kIncrement);
}

float tsd_at(const slam::TsdGrid& grid, Eigen::Vector2f world) {
  const Eigen::Vector2f g = grid.to_grid(world);
  const slam::TsdCell* c =
      grid.cell(static_cast<int>(std::floor(g.x())), static_cast<int>(std::floor(g.y())));
  return c != nullptr && c->weight > 0.0f ? c->tsd : std::nanf("");
}

const slam::ForcedSurface kPane{{2.0f, -0.2f}, {2.0f, 0.2f}, {-1.0f, 0.0f}, {}};

TEST(KnownObjects, AForcedSurfaceWornAwayByBeamsIsForcedAgain) {
  slam::TsdGrid grid;
  push_wall(grid, 3);
  ASSERT_GT(tsd_at(grid, {2.0f, 0.0f}), 0.5f) << "x = 2 is free space before the pane";
  KnownObjects known;
  known.remember_surface(kPane);
  ASSERT_EQ(known.reassert(grid), 1u);
  const float forced = tsd_at(grid, {2.01f, 0.0f});
  ASSERT_LE(forced, 0.0f) << "the pane's core";
  push_wall(grid, 20);  // the beams go on through the pane (glass)
  EXPECT_GT(tsd_at(grid, {2.01f, 0.0f}), 0.0f) << "worn away: the case the class is for";
  EXPECT_EQ(known.reassert(grid), 1u);
  EXPECT_EQ(tsd_at(grid, {2.01f, 0.0f}), forced);
}

// A sideboard 10 cm behind a pane, seen through it: the first force writes the whole band and
// takes the sideboard's face with it; forced again, only the core and a cell each side are.
TEST(KnownObjects, ASurfaceForcedAgainKeepsWhatWasMeasuredJustBehindIt) {
  const slam::ForcedSurface pane{{2.88f, -0.2f}, {2.88f, 0.2f}, {-1.0f, 0.0f}, {}};
  slam::TsdGrid whole;
  push_wall(whole, 3);
  ASSERT_LE(tsd_at(whole, {3.01f, 0.0f}), 0.0f) << "the wall's face";
  std::vector<Eigen::Vector2i> scratch;
  slam::force_surface(whole, pane, scratch);
  EXPECT_GT(tsd_at(whole, {3.01f, 0.0f}), 0.0f) << "the whole band reaches 25 cm behind the pane";

  slam::TsdGrid grid;
  push_wall(grid, 3);
  KnownObjects known;
  known.remember_surface(pane);
  known.reassert(grid);
  EXPECT_LE(tsd_at(grid, {2.89f, 0.0f}), 0.0f) << "the pane's core";
  EXPECT_GT(tsd_at(grid, {2.96f, 0.0f}), 0.0f) << "free between the pane and the wall";
  EXPECT_LE(tsd_at(grid, {3.01f, 0.0f}), 0.0f) << "the wall's face, kept";
}

TEST(KnownObjects, TheSameObjectRefittedReplacesItsEarlierSelf) {
  KnownObjects known;
  known.remember_surface(kPane);
  slam::ForcedSurface refit = kPane;
  refit.a += Eigen::Vector2f(0.05f, 0.1f);
  known.remember_surface(refit);
  EXPECT_EQ(known.surfaces(), 1u);
  slam::ForcedSurface other = kPane;
  other.a.x() = other.b.x() = 2.5f;  // 50 cm away: another pane
  known.remember_surface(other);
  EXPECT_EQ(known.surfaces(), 2u);

  known.remember_mirror({{0.0f, 1.0f}, {1.0f, 1.0f}, slam::ObjectKind::kMirror});
  known.remember_mirror({{0.0f, 1.02f}, {1.0f, 0.98f}, slam::ObjectKind::kMirror});
  EXPECT_EQ(known.mirrors(), 1u);
}

TEST(KnownObjects, ABeamThroughAKnownMirrorIsTheMirrors) {
  KnownObjects known;
  known.remember_mirror({{1.0f, -0.5f}, {1.0f, 0.5f}, slam::ObjectKind::kMirror});
  EXPECT_TRUE(known.through_mirror({}, {2.0f, 0.0f}));
  EXPECT_TRUE(known.through_mirror({}, {2.0f, 1.08f})) << "within the end margin (5 cm at 1 m)";
  EXPECT_FALSE(known.through_mirror({}, {2.0f, 1.3f})) << "past the mirror's end";
  EXPECT_FALSE(known.through_mirror({}, {0.9f, 0.0f})) << "ends before the mirror";
}

TEST(KnownObjects, AResetForgetsEverything) {
  KnownObjects known;
  known.remember_surface(kPane);
  known.remember_mirror({{1.0f, -0.5f}, {1.0f, 0.5f}, slam::ObjectKind::kMirror});
  known.clear();
  EXPECT_EQ(known.surfaces(), 0u);
  EXPECT_EQ(known.mirrors(), 0u);
  EXPECT_FALSE(known.through_mirror({}, {2.0f, 0.0f}));
  slam::TsdGrid grid;
  EXPECT_EQ(known.reassert(grid), 0u);
}

}  // namespace
}  // namespace refmap::pipeline
