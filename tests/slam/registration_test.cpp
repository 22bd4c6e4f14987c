#include "slam/registration.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/slam/synthetic_room.hpp"

namespace refmap::slam {
namespace {

class RegistrationTest : public ::testing::TestWithParam<Pose2> {};

// The model is raycast at the prediction p0; the scan comes from p0 * offset.
TEST_P(RegistrationTest, RecoversAKnownOffset) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdGrid grid;
  const Pose2 p0{0.3, -0.2, 0.1};
  grid.push(testing::scan(walls, p0, beams), p0, beams.angle_increment);
  Model model;
  raycast(grid, p0, beams, {}, model);
  const Pose2 truth = p0 * GetParam();
  Registration reg;
  const RegistrationResult r = reg.align(testing::scan(walls, truth, beams), model, grid, p0);
  EXPECT_TRUE(r.valid);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.iterations, 80);
  EXPECT_NEAR(r.pose.x, truth.x, 0.01);
  EXPECT_NEAR(r.pose.y, truth.y, 0.01);
  EXPECT_NEAR(wrap_angle(r.pose.yaw - truth.yaw), 0.0, 0.003);
  EXPECT_LT(r.rms, 0.01f);
  EXPECT_GT(r.inlier_fraction, 0.7f);
}

INSTANTIATE_TEST_SUITE_P(Offsets, RegistrationTest,
                         ::testing::Values(Pose2{0.0, 0.0, 0.0}, Pose2{0.05, -0.03, 0.02},
                                           Pose2{0.3, 0.2, -0.15}, Pose2{-0.6, 0.4, 0.35},
                                           Pose2{0.8, -0.5, -0.6}));

TEST(Registration, SmallOffsetNeedsNoCoarseSearch) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdGrid grid;
  grid.push(testing::scan(walls, {}, beams), {}, beams.angle_increment);
  Model model;
  raycast(grid, {}, beams, {}, model);
  Registration reg;
  const auto r = reg.align(testing::scan(walls, {0.04, 0.02, 0.01}, beams), model, grid, {});
  EXPECT_FALSE(r.coarse_used);
  EXPECT_NEAR(r.pose.x, 0.04, 0.005);
}

// A featureless corridor (walls y = +-1, ends beyond the range) seen over 180 deg with an 8 m
// range, as a young map sees it: scan 0 facing +x; scan 1 from the same spot turned by -35 deg
// also sees the wall behind the sensor, which the map does not know. Sliding along the axis puts
// those points onto known wall, so the inlier count favours a wrong pose; the scan holds no
// information along the axis, and the motion prior (here: no motion) must decide there.
std::vector<testing::Wall> corridor() { return {{{-30, -1}, {30, -1}}, {{-30, 1}, {30, 1}}}; }

BeamGeometry half_circle() {
  BeamGeometry b;
  b.angle_min = -1.5707963f;
  b.angle_increment = 0.0174533f;  // 1 deg, 181 beams (a CARMEN FLASER scan)
  b.count = 181;
  b.max_range = 8.0f;
  return b;
}

TEST(Registration, ADegenerateCorridorKeepsThePredictionAlongItsAxis) {
  const auto walls = corridor();
  const BeamGeometry beams = half_circle();
  TsdGrid grid;
  grid.push(testing::scan(walls, {}, beams), {}, beams.angle_increment);
  Model model;
  raycast(grid, {}, beams, {}, model);
  const Pose2 truth{0.0, 0.0, -0.61};  // 35 deg
  const auto points = testing::scan(walls, truth, beams);
  RegistrationOptions o;
  Registration reg(o);
  const RegistrationResult r = reg.align(points, model, grid, {});
  EXPECT_TRUE(r.valid);
  EXPECT_TRUE(r.degenerate_held);
  EXPECT_LT(r.stiffness_ratio, o.degenerate_ratio);
  EXPECT_NEAR(r.pose.x, truth.x, 0.03);
  EXPECT_NEAR(r.pose.y, truth.y, 0.01);
  EXPECT_NEAR(wrap_angle(r.pose.yaw - truth.yaw), 0.0, 0.005);
  // Without the hold the same scan slides along the axis: the case is a real one.
  o.degenerate_ratio = 0.0f;
  Registration free_run(o);
  const RegistrationResult slid = free_run.align(points, model, grid, {});
  EXPECT_FALSE(slid.degenerate_held);
  EXPECT_GT(std::abs(slid.pose.x - truth.x), 0.1);
}

// The room seen from the origin: at the true pose no point lies in known free space; with the
// pose 0.5 m towards -x, the points of the x = 6 wall land 0.5 m inside the room, where the
// beams passed (those of the x = -4 wall land outside it, in unknown space: no conflict).
TEST(Registration, PointsInKnownFreeSpaceAreConflicts) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdGrid grid;
  const auto points = testing::scan(walls, {}, beams);
  grid.push(points, {}, beams.angle_increment);
  const Registration reg;
  EXPECT_LT(reg.conflict_fraction(points, grid, {}), 0.01f);
  EXPECT_GT(reg.conflict_fraction(points, grid, {-0.5, 0.0, 0.0}), 0.15f);
  EXPECT_EQ(reg.conflict_fraction({}, grid, {}), 0.0f);
}

TEST(Registration, EmptyModelIsInvalid) {
  TsdGrid grid;
  Model model;
  Registration reg;
  const auto r = reg.align(testing::scan(testing::room(), {}, BeamGeometry{}), model, grid, {});
  EXPECT_FALSE(r.valid);
}

}  // namespace
}  // namespace refmap::slam
