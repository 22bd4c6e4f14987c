// Issue 14: a long corridor scanned by a 181-beam scanner of 80 m range (the CARMEN logs'
// SICK) about 1 m apart. Along the corridor only its distant end wall, hit by a few beams,
// tells where the robot is; counted point by point it weighs less than the search's motion
// prior, weighted by the surface length its beams span it decides. Ground truth: the corridor's
// construction.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "slam/correlative_search.hpp"
#include "slam/tsd_grid.hpp"
#include "tests/slam/synthetic_room.hpp"

namespace refmap::slam {
namespace {

constexpr double kOneDegree = std::numbers::pi / 180.0;
constexpr double kHalfBeam = 0.5 * kOneDegree;

// A 2.4 m wide corridor (y in [-1.2, 1.2]) from x = -2 m to its end wall at x = 38 m.
std::vector<testing::Wall> long_corridor() {
  return {{{-2, -1.2}, {38, -1.2}},
          {{38, -1.2}, {38, 1.2}},
          {{38, 1.2}, {-2, 1.2}},
          {{-2, 1.2}, {-2, -1.2}}};
}

// 181 beams over 180 degrees, 80 m.
BeamGeometry sick() {
  BeamGeometry b;
  b.count = 181;
  b.angle_min = static_cast<float>(-90.0 * kOneDegree);
  b.angle_increment = static_cast<float>(kOneDegree);
  b.max_range = 80.0f;
  return b;
}

struct Outcome {
  SearchCandidate found;
  int end_wall_points = 0;  // scan points on the end wall
  std::size_t points = 0;
};

// The map holds one scan from x = 0; the next scan is taken 1 m further on, and the search
// starts from a prediction that did not move (a lagging constant-velocity prior).
Outcome search_after_one_metre(bool range_weight) {
  const auto walls = long_corridor();
  const BeamGeometry beams = sick();
  TsdGrid map;
  for (double x : {0.0, 0.31, 0.62}) {
    map.push(testing::scan(walls, {x, 0.0, 0.0}, beams), Pose2{x, 0.0, 0.0}, beams.angle_increment);
  }
  const Pose2 truth{1.62, 0.0, kHalfBeam};
  const auto points = testing::scan(walls, truth, beams);
  CorrelativeSearchOptions o;
  o.max_range = 40.0f;  // the end wall (37 m away) is used
  o.range_weight = range_weight;
  o.window_rotation = 0.05f;  // the rotation is known well; keeps the test quick
  CorrelativeSearch search(o);
  Outcome out;
  out.found = search.search(map, points, Pose2{0.62, 0.0, kHalfBeam});
  out.points = points.size();
  for (const auto& p : points) out.end_wall_points += (truth * p).x() > 37.9f ? 1 : 0;
  return out;
}

TEST(CorridorEnd, RangeWeightedSearchFindsTheMotionFromTheDistantEndWall) {
  const Outcome o = search_after_one_metre(true);
  ASSERT_TRUE(o.found.found);
  EXPECT_NEAR(o.found.pose.x, 1.62, 0.05);  // one match cell
  EXPECT_NEAR(o.found.pose.y, 0.0, 0.05);
  EXPECT_NEAR(o.found.pose.yaw, kHalfBeam, 0.5 * kOneDegree);
}

// Why the weighting is needed: 3 of 181 points on the end wall add at most 3 / 181 = 0.017 to
// the mean score, less than the motion prior's 0.03 / m^2 for the 1 m step; the side walls
// score alike all along the corridor, so the count-based search keeps the prediction.
TEST(CorridorEnd, CountedPointByPointTheEndWallLosesToTheMotionPrior) {
  const Outcome o = search_after_one_metre(false);
  ASSERT_TRUE(o.found.found);
  ASSERT_LE(o.end_wall_points, 4);
  EXPECT_LT(static_cast<double>(o.end_wall_points) / static_cast<double>(o.points),
            CorrelativeSearchOptions{}.prior_translation);
  EXPECT_LT(o.found.pose.x, 1.12);  // nearer the prediction than the truth
}

}  // namespace
}  // namespace refmap::slam
