#include "slam/raycast.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tests/slam/synthetic_room.hpp"

namespace refmap::slam {
namespace {

TEST(Raycast, FindsTheWallDistanceAndNormal) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdGrid grid;
  const Pose2 pose{0.0, 0.0, 0.0};
  grid.push(testing::scan(walls, pose, beams), pose, beams.angle_increment);
  Model model;
  RaycastOptions every_beam;
  every_beam.min_point_spacing = 0.0f;
  raycast(grid, pose, beams, every_beam, model);
  EXPECT_GT(model.points.size(), 1000U);  // of 1081 beams; misses only at corners
  ASSERT_EQ(model.points.size(), model.normals.size());
  ASSERT_EQ(model.points.size(), model.beams.size());
  int checked = 0, off = 0;
  for (std::size_t k = 0; k < model.points.size(); ++k) {
    const double a = beams.angle(model.beams[k]);
    const double truth = testing::trace(walls, {0, 0}, {std::cos(a), std::sin(a)});
    const double error = std::abs(model.points[k].norm() - truth);
    EXPECT_LT(error, 0.1) << "beam " << model.beams[k];
    if (error > 0.01) ++off;      // only rays grazing a corner
    if (model.beams[k] == 540) {  // straight ahead: the wall x = 6, facing the sensor
      EXPECT_NEAR(model.points[k].x(), 6.0f, 0.005f);
      EXPECT_NEAR(model.normals[k].x(), -1.0f, 0.01f);
      EXPECT_NEAR(model.normals[k].y(), 0.0f, 0.05f);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 1);
  EXPECT_LT(off, 6);
}

TEST(Raycast, FromAnotherPoseSeesTheSameWalls) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdGrid grid;
  for (const Pose2 p : {Pose2{0, 0, 0}, Pose2{0.5, 0.3, 1.0}, Pose2{-1.0, -0.5, 2.5}}) {
    grid.push(testing::scan(walls, p, beams), p, beams.angle_increment);
  }
  const Pose2 view{0.2, -0.4, 0.6};
  Model model;
  RaycastOptions every_beam;
  every_beam.min_point_spacing = 0.0f;
  raycast(grid, view, beams, every_beam, model);
  EXPECT_GT(model.points.size(), 950U);
  int far_off = 0;
  for (std::size_t k = 0; k < model.points.size(); ++k) {
    const double a = view.yaw + beams.angle(model.beams[k]);
    const double truth = testing::trace(walls, {view.x, view.y}, {std::cos(a), std::sin(a)});
    const double r = (model.points[k] - Eigen::Vector2f(0.2f, -0.4f)).norm();
    if (std::abs(r - truth) > 0.03) ++far_off;
  }
  EXPECT_LT(far_off, 20);
}

// Default options: neighbouring points at least min_point_spacing apart, none lost elsewhere.
TEST(Raycast, ThinnedModelKeepsSpacingAndAccuracy) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdGrid grid;
  const Pose2 pose{0.0, 0.0, 0.0};
  grid.push(testing::scan(walls, pose, beams), pose, beams.angle_increment);
  const RaycastOptions options;
  ASSERT_GT(options.min_point_spacing, 0.0f);
  Model model;
  raycast(grid, pose, beams, options, model);
  ASSERT_EQ(model.points.size(), model.normals.size());
  ASSERT_EQ(model.points.size(), model.beams.size());
  // The room's visible outline is about 25 m: at most one point per spacing.
  EXPECT_GT(model.points.size(), 400U);
  EXPECT_LT(model.points.size(), 1000U);
  float largest_gap = 0.0f;
  for (std::size_t k = 1; k < model.points.size(); ++k) {
    const float gap = (model.points[k] - model.points[k - 1]).norm();
    EXPECT_GE(gap, options.min_point_spacing - 1e-4f) << "point " << k;
    largest_gap = std::max(largest_gap, gap);
  }
  for (std::size_t k = 0; k < model.points.size(); ++k) {
    const double a = beams.angle(model.beams[k]);
    const double truth = testing::trace(walls, {0, 0}, {std::cos(a), std::sin(a)});
    EXPECT_LT(std::abs(model.points[k].norm() - truth), 0.1) << "beam " << model.beams[k];
  }
  // Holes only where the every-beam model has them (the outline jumps behind an obstacle).
  RaycastOptions every_beam;
  every_beam.min_point_spacing = 0.0f;
  Model full;
  raycast(grid, pose, beams, every_beam, full);
  float largest_full_gap = 0.0f;
  for (std::size_t k = 1; k < full.points.size(); ++k) {
    largest_full_gap = std::max(largest_full_gap, (full.points[k] - full.points[k - 1]).norm());
  }
  EXPECT_LT(largest_gap, largest_full_gap + 0.05f);
}

TEST(Raycast, EmptyGridGivesAnEmptyModel) {
  TsdGrid grid;
  Model model;
  raycast(grid, {}, BeamGeometry{}, {}, model);
  EXPECT_TRUE(model.points.empty());
}

}  // namespace
}  // namespace refmap::slam
