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

TEST(Registration, EmptyModelIsInvalid) {
  TsdGrid grid;
  Model model;
  Registration reg;
  const auto r = reg.align(testing::scan(testing::room(), {}, BeamGeometry{}), model, grid, {});
  EXPECT_FALSE(r.valid);
}

}  // namespace
}  // namespace refmap::slam
