#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pipeline/postfilter/history_geometry.hpp"
#include "tests/pipeline/postfilter/segment_through.hpp"

namespace refmap::pipeline::postfilter {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

using testing::segment;

TEST(ReflectAcross, MirrorsAcrossAnAxisAndADiagonal) {
  // y = 2: (3, 5) -> (3, -1).
  const Line2 horizontal = *line_through({0.0f, 2.0f}, {1.0f, 2.0f});
  const Eigen::Vector2f r = reflect_across(horizontal, {3.0f, 5.0f});
  EXPECT_NEAR(r.x(), 3.0f, 1e-5f);
  EXPECT_NEAR(r.y(), -1.0f, 1e-5f);
  // y = x: (a, b) -> (b, a), whichever way the normal points.
  for (const Line2& diagonal :
       {*line_through({0.0f, 0.0f}, {1.0f, 1.0f}), *line_through({1.0f, 1.0f}, {0.0f, 0.0f})}) {
    const Eigen::Vector2f d = reflect_across(diagonal, {4.0f, -1.5f});
    EXPECT_NEAR(d.x(), -1.5f, 1e-5f);
    EXPECT_NEAR(d.y(), 4.0f, 1e-5f);
  }
  // A point on the line stays; reflecting twice is the identity.
  const Line2 tilted = *line_through({1.0f, 0.5f}, {2.0f, 3.0f});
  const Eigen::Vector2f on = reflect_across(tilted, {1.5f, 1.75f});
  EXPECT_NEAR(on.x(), 1.5f, 1e-5f);
  EXPECT_NEAR(on.y(), 1.75f, 1e-5f);
  const Eigen::Vector2f twice = reflect_across(tilted, reflect_across(tilted, {-2.0f, 7.0f}));
  EXPECT_NEAR(twice.x(), -2.0f, 1e-4f);
  EXPECT_NEAR(twice.y(), 7.0f, 1e-4f);
}

TEST(ToSensorFrame, KeepsPointsOnTheLine) {
  const Line2 world = *line_through({2.0f, 1.0f}, {3.0f, 4.0f});
  const slam::Pose2 pose{1.5, -0.7, 2.1};
  const Line2 local = to_sensor_frame(world, pose);
  for (const Eigen::Vector2f& p :
       {Eigen::Vector2f(2.0f, 1.0f), Eigen::Vector2f(3.0f, 4.0f), Eigen::Vector2f(2.5f, 2.5f)}) {
    EXPECT_NEAR(local.signed_distance(pose.inverse() * p), 0.0f, 1e-5f);
  }
  EXPECT_NEAR(local.normal.norm(), 1.0f, 1e-6f);
}

// A 1 m mirror from (4, 1) to (4, 2), seen from a sensor at (1, 1.5) that looks away from it
// (yaw 180 deg: the mirror is behind the sensor's x axis, at sensor angle ~0 +- pi).
TEST(Place, SectorFromAnArbitrarySensorPose) {
  const LineSegment mirror = segment({4.0f, 1.0f}, {4.0f, 2.0f});
  const slam::Pose2 pose{1.0, 1.5, std::numbers::pi};
  const ObjectView view = view_from(mirror, pose, 0.0f);
  const slam::Pose2 to_sensor = pose.inverse();
  const auto where = [&](Eigen::Vector2f world) {
    return place(view, to_sensor * world, 0.05f).placement;
  };
  // Straight through the mirror's middle: in front, on, behind.
  EXPECT_EQ(where({3.0f, 1.5f}), Placement::kFront);
  EXPECT_EQ(where({4.03f, 1.5f}), Placement::kOn);
  EXPECT_EQ(where({6.0f, 1.5f}), Placement::kBehind);
  // Behind the mirror but outside its sector (the beam passes beside it).
  EXPECT_EQ(where({6.0f, 3.5f}), Placement::kOutside);
  EXPECT_EQ(where({6.0f, -0.5f}), Placement::kOutside);
  // The opposite direction: not in the sector although it is "behind" the line's far side.
  EXPECT_EQ(where({-2.0f, 1.5f}), Placement::kOutside);
  // The sector crosses +-pi in the sensor frame and is still one arc.
  EXPECT_TRUE(view.sector.contains(kPi));
  EXPECT_TRUE(view.sector.contains(-kPi + 0.1f));
  EXPECT_FALSE(view.sector.contains(0.0f));
  // Along the beam, the line is 3 m away straight ahead of the mirror.
  EXPECT_NEAR(place(view, to_sensor * Eigen::Vector2f(5.0f, 1.5f), 0.05f).line_range_m, 3.0f,
              1e-4f);
}

// The same world point is behind the mirror from one pose and in front of it (outside the
// sector) from another: the sector is taken about the scan's sensor, not the map origin.
TEST(Place, DependsOnTheScanPoseNotTheOrigin) {
  const LineSegment mirror = segment({4.0f, 1.0f}, {4.0f, 2.0f});
  const Eigen::Vector2f point(5.0f, 1.5f);
  const slam::Pose2 facing{2.0, 1.5, 0.3};
  const slam::Pose2 beside{4.5, -3.0, 1.2};
  EXPECT_EQ(place(view_from(mirror, facing, 0.0f), facing.inverse() * point, 0.05f).placement,
            Placement::kBehind);
  EXPECT_EQ(place(view_from(mirror, beside, 0.0f), beside.inverse() * point, 0.05f).placement,
            Placement::kOutside);
}

TEST(Place, MarginWidensTheSector) {
  const LineSegment mirror = segment({4.0f, 1.0f}, {4.0f, 2.0f});
  const slam::Pose2 pose{1.0, 1.5, 0.0};
  // Just beyond the end as seen from the sensor: 2 deg outside the edge ray.
  const float edge = std::atan2(0.5f, 3.0f) + 2.0f * kPi / 180.0f;
  const Eigen::Vector2f p = 5.0f * Eigen::Vector2f(std::cos(edge), std::sin(edge));
  EXPECT_EQ(place(view_from(mirror, pose, 0.0f), p, 0.05f).placement, Placement::kOutside);
  EXPECT_EQ(place(view_from(mirror, pose, 0.043633231f), p, 0.05f).placement, Placement::kBehind);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
