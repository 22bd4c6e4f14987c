#include "tools/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace refmap::sim {
namespace {

TEST(Trajectory, InterpolatesLinearlyAndHoldsAtTheEnds) {
  const Trajectory tr({{0.0, {0, 0, 0}}, {2.0, {2, 4, 0}}});
  EXPECT_NEAR(tr.pose_at(1.0).x, 1.0, 1e-12);
  EXPECT_NEAR(tr.pose_at(1.0).y, 2.0, 1e-12);
  EXPECT_NEAR(tr.pose_at(-1.0).x, 0.0, 1e-12);
  EXPECT_NEAR(tr.pose_at(5.0).y, 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(tr.duration(), 2.0);
}

TEST(Trajectory, YawTakesTheShortestArc) {
  const double a = deg_to_rad(170.0);
  const Trajectory tr({{0.0, {0, 0, a}}, {1.0, {0, 0, -a}}});
  // Through 180 degrees, not through 0.
  EXPECT_NEAR(std::abs(tr.pose_at(0.5).yaw), std::numbers::pi, 1e-9);
  EXPECT_NEAR(tr.pose_at(0.25).yaw, deg_to_rad(175.0), 1e-9);
}

TEST(Trajectory, WaypointLegsTakeTheLongerOfDrivingAndTurning) {
  const std::vector<Waypoint> w = {
      {{0, 0, 0}}, {{3, 0, 0}}, {{3, 0, std::numbers::pi / 2}}, {{3, 3, std::numbers::pi / 2}}};
  const auto poses = time_waypoints(w, 0.5, deg_to_rad(45.0));
  ASSERT_EQ(poses.size(), 4U);
  EXPECT_NEAR(poses[1].t, 6.0, 1e-9);  // 3 m at 0.5 m/s
  EXPECT_NEAR(poses[2].t, 8.0, 1e-9);  // 90 degrees at 45 deg/s
  EXPECT_NEAR(poses[3].t, 14.0, 1e-9);
}

}  // namespace
}  // namespace refmap::sim
