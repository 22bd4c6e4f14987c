#include "slam/reflection.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace refmap::slam {
namespace {

constexpr float kTol = 1e-5f;

void expect_near(const Eigen::Vector2f& got, const Eigen::Vector2f& want, float tol = kTol) {
  EXPECT_NEAR(got.x(), want.x(), tol);
  EXPECT_NEAR(got.y(), want.y(), tol);
}

TEST(Reflection, AxisAlignedMirrors) {
  // The line x = 2 (vertical): x -> 4 - x.
  expect_near(reflect_point({3.0f, 1.0f}, {2.0f, -1.0f}, {2.0f, 5.0f}), {1.0f, 1.0f});
  expect_near(reflect_point({-1.5f, 7.0f}, {2.0f, -1.0f}, {2.0f, 5.0f}), {5.5f, 7.0f});
  // The line y = -1 (horizontal), given right to left: y -> -2 - y.
  expect_near(reflect_point({0.5f, 2.0f}, {3.0f, -1.0f}, {-3.0f, -1.0f}), {0.5f, -4.0f});
  // Directions lose the translation: across x = 2 only the x component flips.
  expect_near(reflect_direction({0.6f, 0.8f}, {2.0f, -1.0f}, {2.0f, 5.0f}), {-0.6f, 0.8f});
}

TEST(Reflection, ObliqueMirror) {
  // The line y = x: (x, y) -> (y, x); through (1, 0) at 45 degrees, y = x - 1: (x, y) -> (y + 1, x
  // - 1).
  expect_near(reflect_point({3.0f, -2.0f}, {0.0f, 0.0f}, {1.0f, 1.0f}), {-2.0f, 3.0f});
  expect_near(reflect_point({0.0f, 0.0f}, {1.0f, 0.0f}, {3.0f, 2.0f}), {1.0f, -1.0f});
  expect_near(reflect_point({2.0f, 3.0f}, {1.0f, 0.0f}, {3.0f, 2.0f}), {4.0f, 1.0f});
  // The line 3x + 4y = 12 (through (4, 0) and (0, 3)): the origin maps to 2 * 12/25 * (3, 4).
  expect_near(reflect_point({0.0f, 0.0f}, {4.0f, 0.0f}, {0.0f, 3.0f}), {2.88f, 3.84f});
  EXPECT_NEAR(signed_distance({0.0f, 0.0f}, {4.0f, 0.0f}, {0.0f, 3.0f}), 2.4f, kTol);
  EXPECT_NEAR(signed_distance({0.0f, 0.0f}, {0.0f, 3.0f}, {4.0f, 0.0f}), -2.4f, kTol);
}

TEST(Reflection, PointOnTheLineStaysAndTwiceIsIdentity) {
  const Eigen::Vector2f a(0.3f, -1.2f), b(2.1f, 0.7f);
  for (const float s : {-1.0f, 0.0f, 0.4f, 1.0f, 2.5f}) {
    const Eigen::Vector2f on = a + s * (b - a);
    expect_near(reflect_point(on, a, b), on, 1e-5f);
    EXPECT_NEAR(signed_distance(on, a, b), 0.0f, 1e-5f);
  }
  for (const auto& p :
       {Eigen::Vector2f(5.0f, -3.0f), Eigen::Vector2f(-2.0f, 4.5f), Eigen::Vector2f(0.0f, 0.0f)}) {
    const Eigen::Vector2f r = reflect_point(p, a, b);
    expect_near(reflect_point(r, a, b), p, 1e-5f);
    // Mirror image: same distance, other side; the segment joining them is bisected by the line.
    EXPECT_NEAR(signed_distance(r, a, b), -signed_distance(p, a, b), 1e-5f);
    EXPECT_NEAR(signed_distance(0.5f * (p + r), a, b), 0.0f, 1e-5f);
  }
  // A degenerate segment changes nothing.
  expect_near(reflect_point({1.0f, 2.0f}, a, a), {1.0f, 2.0f});
}

TEST(Reflection, VirtualSensorPose) {
  const Eigen::Vector2f a(2.0f, -1.0f), b(2.0f, 5.0f);  // x = 2
  const Pose2 sensor{0.5, 1.0, 0.3};
  const Pose2 virt = reflect_pose(sensor, a, b);
  EXPECT_NEAR(virt.x, 3.5, 1e-6);
  EXPECT_NEAR(virt.y, 1.0, 1e-6);
  EXPECT_NEAR(virt.yaw, std::numbers::pi - 0.3, 1e-6);  // heading (cos, sin) -> (-cos, sin)
  // Twice is the identity, for an oblique line too.
  const Eigen::Vector2f c(-1.0f, 0.5f), d(1.5f, 2.0f);
  const Pose2 twice = reflect_pose(reflect_pose(sensor, c, d), c, d);
  EXPECT_NEAR(twice.x, sensor.x, 1e-5);
  EXPECT_NEAR(twice.y, sensor.y, 1e-5);
  EXPECT_NEAR(wrap_angle(twice.yaw - sensor.yaw), 0.0, 1e-6);
  // The frame's y axis flips: R(pose * (x, y)) == R(pose) * (x, -y).
  const Pose2 v = reflect_pose(sensor, c, d);
  for (const auto& p :
       {Eigen::Vector2f(1.0f, 0.0f), Eigen::Vector2f(2.0f, 3.0f), Eigen::Vector2f(-0.5f, -4.0f)}) {
    expect_near(reflect_point(sensor * p, c, d), v * Eigen::Vector2f(p.x(), -p.y()), 1e-5f);
  }
}

TEST(Reflection, BeamThroughSegment) {
  const Eigen::Vector2f a(3.0f, -1.0f), b(3.0f, 1.0f);  // x = 3, |y| <= 1
  const auto hit = beam_crossing({0.0f, 0.0f}, {1.0f, 0.25f}, a, b);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->range, std::hypot(3.0f, 0.75f), kTol);  // direction normalised
  expect_near(hit->point, {3.0f, 0.75f});
  EXPECT_NEAR(hit->along, 0.875f, kTol);
  // Misses: past the end, pointing away, parallel, too short.
  EXPECT_FALSE(beam_crossing({0.0f, 0.0f}, {1.0f, 0.5f}, a, b));
  EXPECT_FALSE(beam_crossing({0.0f, 0.0f}, {-1.0f, 0.0f}, a, b));
  EXPECT_FALSE(beam_crossing({0.0f, 0.0f}, {0.0f, 1.0f}, a, b));
  EXPECT_FALSE(beam_crossing({0.0f, 0.0f}, {1.0f, 0.0f}, a, b, 2.9f));
  EXPECT_FALSE(beam_crossing({0.0f, 0.0f}, {0.0f, 0.0f}, a, b));
  // The margin lengthens the segment: y = 1.05 at x = 3 is 5 cm past b.
  EXPECT_FALSE(beam_crossing({0.0f, 0.0f}, {3.0f, 1.05f}, a, b, 10.0f, 0.04f));
  EXPECT_TRUE(beam_crossing({0.0f, 0.0f}, {3.0f, 1.05f}, a, b, 10.0f, 0.06f));
  // From a sensor pose to a sensor-frame end point: only beams that reach the segment count.
  const Pose2 pose{0.0, 0.0, std::numbers::pi / 2};            // facing +y: sensor x is world y
  EXPECT_TRUE(beam_crossing_to(pose, {0.5f, -5.0f}, a, b));    // world (5, 0.5): through
  EXPECT_FALSE(beam_crossing_to(pose, {0.25f, -1.0f}, a, b));  // world (1, 0.25): short of it
  EXPECT_FALSE(beam_crossing_to(pose, {2.0f, -5.0f}, a, b));   // world (5, 2): beside it
}

TEST(Reflection, BackProjectionOfAPhantom) {
  // Mirror x = 3 (|y| <= 1); sensor at (0, 0.5) facing +x; the true wall is y = -2 (in front).
  // A beam at -15 degrees meets the mirror at y = 0.5 - 3 tan 15 and is reflected back, down to
  // y = -2; the phantom is reported at the total path length along the original beam.
  const Eigen::Vector2f a(3.0f, -1.0f), b(3.0f, 1.0f);
  const Pose2 pose{0.0, 0.5, 0.0};
  const float angle = -15.0f * std::numbers::pi_v<float> / 180.0f;
  const Eigen::Vector2f d(std::cos(angle), std::sin(angle));
  const float to_mirror = 3.0f / d.x();
  const Eigen::Vector2f m = Eigen::Vector2f(0.0f, 0.5f) + to_mirror * d;
  const Eigen::Vector2f d2(-d.x(), d.y());
  const float beyond = (-2.0f - m.y()) / d2.y();
  const Eigen::Vector2f truth = m + beyond * d2;
  const Eigen::Vector2f phantom_sensor =
      (to_mirror + beyond) * d;  // sensor frame = world - (0, 0.5)

  const auto bp = back_project(pose, phantom_sensor, a, b);
  ASSERT_TRUE(bp);
  expect_near(bp->true_point, truth, 1e-4f);
  EXPECT_NEAR(bp->true_point.y(), -2.0f, 1e-4f);
  expect_near(bp->mirror_point, m, 1e-4f);
  expect_near(bp->direction, d2, 1e-5f);
  EXPECT_NEAR(bp->range_to_mirror, to_mirror, 1e-4f);
  EXPECT_NEAR(bp->range_beyond, beyond, 1e-4f);
  expect_near(bp->virtual_sensor, {6.0f, 0.5f}, 1e-5f);
  // The true point lies on the virtual sensor's beam at the measured range.
  expect_near(bp->virtual_sensor + (to_mirror + beyond) * d2, truth, 1e-4f);

  // A point whose beam does not reach the mirror, or passes beside it, is no phantom of it.
  EXPECT_FALSE(back_project(pose, {2.0f, 0.0f}, a, b));
  EXPECT_FALSE(back_project(pose, {6.0f, 3.0f}, a, b));
}

TEST(Reflection, FacingMirrorsReflectABeamAgain) {
  // Mirrors at y = 0 and y = 2 (x 0..4), facing each other across a 2 m corridor. A beam leaves
  // the south mirror at (1, 0) heading up and east at 45 degrees with 5 m left: it meets the
  // north mirror at (3, 2) after 2 sqrt 2, turns down and ends 5 - 2 sqrt 2 further on, at
  // (3 + r / sqrt 2, 2 - r / sqrt 2), short of the south mirror again.
  const std::vector<MirrorSegment> mirrors{{{0.0f, 2.0f}, {4.0f, 2.0f}}};
  const float s2 = std::sqrt(2.0f);
  const BeamLeg leg =
      follow_reflections({{1.0f, 0.0f}, {1.0f / s2, 1.0f / s2}, 5.0f}, mirrors, 0.0f);
  EXPECT_EQ(leg.bounces, 1);
  expect_near(leg.origin, {3.0f, 2.0f}, 1e-5f);
  expect_near(leg.direction, {1.0f / s2, -1.0f / s2}, 1e-5f);
  const float rest = 5.0f - 2.0f * s2;
  EXPECT_NEAR(leg.range, rest, 1e-5f);

  // With the south mirror it starts on in the list too (index 0) and 7 m left, it comes back
  // down to (5, 0): beyond the south mirror's end (x <= 4), so it ends at its range.
  const std::vector<MirrorSegment> both{{{0.0f, 0.0f}, {4.0f, 0.0f}}, mirrors[0]};
  const BeamLeg past =
      follow_reflections({{1.0f, 0.0f}, {1.0f / s2, 1.0f / s2}, 7.0f}, both, 0.0f, 0);
  EXPECT_EQ(past.bounces, 1);
  EXPECT_NEAR(past.range, 7.0f - 2.0f * s2, 1e-5f);
  // Mirrors x 0..6, steeper (1 east per 2 up): it bounces north at (2, 2), south at (3, 0), north
  // again at (4, 2), then ends 1 m along the fourth leg.
  const std::vector<MirrorSegment> longer{{{0.0f, 0.0f}, {6.0f, 0.0f}},
                                          {{0.0f, 2.0f}, {6.0f, 2.0f}}};
  const Eigen::Vector2f steep = Eigen::Vector2f(1.0f, 2.0f).normalized();
  const float leg_length = std::sqrt(5.0f);
  const BeamLeg bounced =
      follow_reflections({{1.0f, 0.0f}, steep, 3.0f * leg_length + 1.0f}, longer, 0.0f, 0);
  EXPECT_EQ(bounced.bounces, 3);
  expect_near(bounced.origin, {4.0f, 2.0f}, 1e-4f);
  expect_near(bounced.direction, {steep.x(), -steep.y()}, 1e-5f);
  EXPECT_NEAR(bounced.range, 1.0f, 1e-4f);
  // A beam that meets no mirror is its own last leg; the bounce limit stops a long one.
  const BeamLeg none = follow_reflections({{1.0f, 1.0f}, {1.0f, 0.0f}, 3.0f}, longer, 0.0f);
  EXPECT_EQ(none.bounces, 0);
  EXPECT_NEAR(none.range, 3.0f, 1e-6f);
  EXPECT_EQ(follow_reflections({{1.0f, 0.0f}, steep, 100.0f}, longer, 0.0f, 0, 2).bounces, 2);
}

}  // namespace
}  // namespace refmap::slam
