// Whether a sight line went through a mirror (slam/sight_line.hpp; issue 15, "Do no harm"):
// geometry worked by hand for a 1 m mirror on the y axis (x = 0, y 0..1), seen from x = -2.
#include "slam/sight_line.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace refmap::slam {
namespace {

const Eigen::Vector2f kA(0.0f, 0.0f), kB(0.0f, 1.0f);

SightCrossingOptions options() {
  SightCrossingOptions o;
  o.segment_margin_m = 0.02f;
  o.beam_increment = 0.00436332313f;  // 0.25 degree
  o.behind_m = 0.05f;
  return o;
}

TEST(SightLine, ALineThroughTheMirrorMeetsItsLineWhereItCrossed) {
  // From (-2, 0.5) to (2, 0.5): crosses at 2 m.
  const auto t = sight_line_through({{-2.0f, 0.5f}, {2.0f, 0.5f}, 0.0f}, kA, kB, options());
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 2.0f, 1e-5f);
  // Ending in front of the mirror, or on its surface (within behind_m), is no crossing.
  EXPECT_FALSE(sight_line_through({{-2.0f, 0.5f}, {-0.5f, 0.5f}, 0.0f}, kA, kB, options()));
  EXPECT_FALSE(sight_line_through({{-2.0f, 0.5f}, {0.03f, 0.5f}, 0.0f}, kA, kB, options()));
}

TEST(SightLine, AnObliqueLinePassingTheEndWithinItsBeamsWidthCrossed) {
  // A line 4 degrees off the mirror's line, passing its lengthened end b' = (0, 1.02) at
  // distance `miss` on the mirror's front side, from 3 m before b' to 3 m past it (ending 21 cm
  // behind the mirror's line).
  const Eigen::Vector2f end(0.0f, 1.02f);
  const float phi = 4.0f * 3.14159265f / 180.0f;          // 4 degrees off the mirror's line
  const Eigen::Vector2f u(std::sin(phi), std::cos(phi));  // heading +y, slightly +x
  const Eigen::Vector2f normal(-u.y(), u.x());            // to the -x (front) side
  for (const float miss : {0.004f, 0.02f}) {
    const Eigen::Vector2f closest = end + miss * normal;
    const SightLine s{closest - 3.0f * u, closest + 3.0f * u, 0.025f};
    // It meets the mirror's line miss / sin(phi) beyond b' (6 cm for 4 mm): outside the margin.
    const float beyond = miss / std::sin(phi);
    ASSERT_GT(beyond, 0.05f);
    // Its half-width at b' (3 m of 6): 3 x 0.25 deg / 2 + 2.5 cm x 3 / 6 = 6.5 + 12.5 mm.
    const float half_width = 0.5f * 3.0f * 0.00436332313f + 0.025f * 0.5f;
    EXPECT_NEAR(sight_line_half_width(s, 6.0f, 3.0f, 0.00436332313f), half_width, 1e-5f);
    const auto t = sight_line_through(s, kA, kB, options());
    if (miss < half_width) {
      ASSERT_TRUE(t.has_value()) << miss;
      // Where it meets the line x = 0: the closest point's x over the heading's x.
      EXPECT_NEAR(*t, 3.0f - closest.x() / u.x(), 1e-3f) << miss;
    } else {
      EXPECT_FALSE(t.has_value()) << miss;
    }
  }
}

TEST(SightLine, ALineWellPastTheEndOrNotReachingTheLineDidNotCross) {
  // Square on, 10 cm past the end: a beam 0.25 degree wide at 2 m is 9 mm wide.
  EXPECT_FALSE(sight_line_through({{-2.0f, 1.1f}, {2.0f, 1.1f}, 0.0f}, kA, kB, options()));
  // Square on, 1 cm past the end: within the 2 cm the ends are known within.
  EXPECT_TRUE(sight_line_through({{-2.0f, 1.01f}, {2.0f, 1.01f}, 0.0f}, kA, kB, options()));
  // 3 cm past, 1 cm past the lengthened end: within the half-width of a line to a 5 cm cell
  // (4.4 mm of beam + 2.5 cm x 2 / 4 of cone at the mirror), not of an exact beam (4.4 mm).
  EXPECT_TRUE(sight_line_through({{-2.0f, 1.03f}, {2.0f, 1.03f}, 0.025f}, kA, kB, options()));
  EXPECT_FALSE(sight_line_through({{-2.0f, 1.03f}, {2.0f, 1.03f}, 0.0f}, kA, kB, options()));
  // Parallel to the mirror, beside it: never behind it.
  EXPECT_FALSE(sight_line_through({{-0.01f, -1.0f}, {-0.01f, 2.0f}, 0.025f}, kA, kB, options()));
}

}  // namespace
}  // namespace refmap::slam
