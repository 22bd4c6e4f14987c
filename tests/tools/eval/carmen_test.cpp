#include "tools/eval/carmen.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "tests/support/shared_data.hpp"
#include "tools/eval/carmen_eval.hpp"

namespace refmap::eval {
namespace {

TEST(Carmen, ParsesAFlaserLine) {
  const auto s = parse_flaser(
      "FLASER 3 1.09 81.91 0.5 0.600266 -0.0320327 -0.354665 0.7 -0.1 -0.3 32.9068 pippo "
      "32.9070");
  ASSERT_TRUE(s.has_value());
  ASSERT_EQ(s->ranges.size(), 3U);
  EXPECT_FLOAT_EQ(s->ranges[1], 81.91f);
  EXPECT_DOUBLE_EQ(s->pose.x, 0.600266);
  EXPECT_DOUBLE_EQ(s->pose.yaw, -0.354665);
  EXPECT_DOUBLE_EQ(s->odom.y, -0.1);
  EXPECT_DOUBLE_EQ(s->ipc_timestamp, 32.9068);
  EXPECT_EQ(s->hostname, "pippo");
  EXPECT_DOUBLE_EQ(s->logger_timestamp, 32.907);
}

TEST(Carmen, RejectsOtherAndMalformedLines) {
  EXPECT_FALSE(parse_flaser("ODOM 0 0 0 0 0 0 0.000246 pippo 0.000246").has_value());
  EXPECT_FALSE(parse_flaser("FLASER 3 1 2 0 0 0 0 0 0 1 host 1").has_value());  // short
  EXPECT_FALSE(parse_flaser("FLASER 1 x 0 0 0 0 0 0 1 host 1").has_value());
  EXPECT_FALSE(parse_flaser("").has_value());
}

TEST(Carmen, ParsesALogSkippingOtherMessages) {
  std::istringstream in(
      "# message formats defined: PARAM SYNC ODOM FLASER\n"
      "PARAM robot_frontlaser_offset 0.0 nohost 0\n"
      "FLASER 2 1.0 2.0 0 0 0 0 0 0 1.0 h 1.0\r\n"
      "ODOM 0 0 0 0 0 0 0.011612 pippo 0.011612\n"
      "FLASER 2 1.0 2.0 0 0 0 0 0 0 1.0 h\n"
      "FLASER 1 3.0 1 2 0.5 1 2 0.5 2.0 h 2.0\n");
  const CarmenLog log = parse_carmen(in);
  ASSERT_EQ(log.scans.size(), 2U);
  EXPECT_EQ(log.malformed, 1);
  EXPECT_DOUBLE_EQ(log.scans[1].pose.x, 1.0);
}

TEST(Carmen, FlaserGeometry) {
  const auto g = flaser_geometry(180);
  EXPECT_EQ(g.count, 180);
  EXPECT_NEAR(g.angle(0), -std::numbers::pi / 2.0, 1e-6);
  EXPECT_NEAR(g.angle_increment, std::numbers::pi / 180.0, 1e-7);
}

TEST(Carmen, MissingFileThrows) {
  EXPECT_THROW(read_carmen_file("/nonexistent/refmap.log"), std::runtime_error);
  EXPECT_THROW(read_carmen_file("/nonexistent/refmap.log.gz"), std::runtime_error);
}

TEST(Carmen, ErrorStats) {
  const ErrorStats s = error_stats({3.0, 1.0, 2.0, 10.0});
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.max, 10.0);
}

// Issue 4 acceptance: the Intel lab log, laser only.
TEST(Carmen, IntelLabRelativeMotionErrors) {
  REFMAP_REQUIRE_SHARED("datasets/intel-corrected.log.gz");
  const CarmenLog log =
      read_carmen_file(::refmap::testing::shared_path("datasets/intel-corrected.log.gz"));
  ASSERT_EQ(log.scans.size(), 910U);
  const CarmenEvalReport r = evaluate_carmen(log, carmen_slam_options());
  EXPECT_EQ(r.scans, 910);
  // Issue 4: no rejected registration (scan 1, a 33.5 deg turn on the spot in a corridor, needs
  // the degenerate-direction rule of slam/registration).
  EXPECT_EQ(r.rejected, 0);
  EXPECT_LE(r.trans_m.mean, 0.05);
  EXPECT_LE(r.rot_deg.mean, 1.0);
}

}  // namespace
}  // namespace refmap::eval
