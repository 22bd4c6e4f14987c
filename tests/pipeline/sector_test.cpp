#include "pipeline/sector.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace refmap::pipeline {
namespace {

constexpr float kDeg = 0.017453292519943295f;

Eigen::Vector2f at(float angle_rad, float range_m = 3.0f) {
  return range_m * Eigen::Vector2f(std::cos(angle_rad), std::sin(angle_rad));
}

TEST(WrapToTwoPi, MapsIntoHalfOpenRange) {
  EXPECT_NEAR(wrap_to_two_pi(-0.5f), kTwoPi - 0.5f, 1e-6f);
  EXPECT_NEAR(wrap_to_two_pi(kTwoPi + 0.25f), 0.25f, 1e-6f);
  EXPECT_GE(wrap_to_two_pi(-1e-9f), 0.0f);
  EXPECT_LT(wrap_to_two_pi(-1e-9f), kTwoPi);
}

TEST(SpanUpAngles, SmallerArcInEitherOrder) {
  for (const Sector sector : {span_up_angles(at(-10 * kDeg), at(10 * kDeg)),
                              span_up_angles(at(10 * kDeg, 5.0f), at(-10 * kDeg, 1.0f))}) {
    EXPECT_NEAR(sector.width_rad, 20 * kDeg, 1e-5f);
    EXPECT_TRUE(sector.contains(0.0f));
    EXPECT_TRUE(sector.contains(-9.99f * kDeg));
    EXPECT_TRUE(sector.contains(9.99f * kDeg));
    EXPECT_FALSE(sector.contains(10.01f * kDeg));
    EXPECT_FALSE(sector.contains(-10.01f * kDeg));
    EXPECT_FALSE(sector.contains(180 * kDeg));
  }
}

TEST(SpanUpAngles, ArcAcrossPlusMinusPi) {
  const Sector sector = span_up_angles(at(170 * kDeg), at(-170 * kDeg));
  EXPECT_NEAR(sector.width_rad, 20 * kDeg, 1e-5f);
  EXPECT_TRUE(sector.contains(180 * kDeg));
  EXPECT_TRUE(sector.contains(-180 * kDeg));
  EXPECT_TRUE(sector.contains(179.9f * kDeg));
  EXPECT_TRUE(sector.contains(-179.9f * kDeg));
  EXPECT_TRUE(sector.contains(170.01f * kDeg));
  EXPECT_TRUE(sector.contains(-170.01f * kDeg));
  EXPECT_FALSE(sector.contains(169.99f * kDeg));
  EXPECT_FALSE(sector.contains(-169.99f * kDeg));
  EXPECT_FALSE(sector.contains(0.0f));
  EXPECT_TRUE(sector.contains(190 * kDeg - 0.001f));  // same direction, unwrapped
}

TEST(SpanUpAngles, MarginWidensBothSides) {
  const Sector sector = span_up_angles(at(100 * kDeg), at(120 * kDeg), 2.5f * kDeg);
  EXPECT_TRUE(sector.contains(97.6f * kDeg));
  EXPECT_FALSE(sector.contains(97.4f * kDeg));
  EXPECT_TRUE(sector.contains(122.4f * kDeg));
  EXPECT_FALSE(sector.contains(122.6f * kDeg));
}

TEST(SpanUpAngles, AboutTheSensorNotAnotherOrigin) {
  // A segment behind-left of the sensor: its sector is about the sensor (the origin of the
  // sensor frame); the prototype tested angles about the map origin instead.
  const Sector sector = span_up_angles({-2.0f, 2.3f}, {-2.0f, 3.5f});
  EXPECT_TRUE(sector.contains(std::atan2(3.0f, -2.0f)));
  EXPECT_FALSE(sector.contains(std::atan2(3.0f, 2.0f)));
}

}  // namespace
}  // namespace refmap::pipeline
