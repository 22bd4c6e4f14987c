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

// Issue 14: the layout from the beam count over the 180 deg field of view. Odd counts have a
// beam at both edges (n - 1 intervals), even counts are that lattice without the last beam.
TEST(Carmen, FlaserGeometryFromTheBeamCount) {
  struct Case {
    int count;
    double step_deg, first_deg, last_deg;
  };
  for (const Case c : {Case{180, 1.0, -90.0, 89.0}, Case{181, 1.0, -90.0, 90.0},
                       Case{360, 0.5, -90.0, 89.5}, Case{361, 0.5, -90.0, 90.0}}) {
    const auto g = flaser_geometry(c.count);
    constexpr double kDeg = std::numbers::pi / 180.0;
    EXPECT_EQ(g.count, c.count);
    EXPECT_NEAR(g.angle_increment, c.step_deg * kDeg, 1e-7) << c.count;
    EXPECT_NEAR(g.angle(0), c.first_deg * kDeg, 1e-6) << c.count;
    EXPECT_NEAR(g.angle(c.count - 1), c.last_deg * kDeg, 1e-5) << c.count;
  }
  // Another field of view (a PARAM line says so): 100 deg over 101 beams.
  const auto g = flaser_geometry(101, 100.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(g.angle(0), -50.0 * std::numbers::pi / 180.0, 1e-6);
  EXPECT_NEAR(g.angle(100), 50.0 * std::numbers::pi / 180.0, 1e-5);
}

TEST(Carmen, ReadsTheFieldOfViewParameter) {
  std::istringstream with(
      "PARAM laser_front_laser_fov 3.14159 1134863807.7 b21 1134863807.7\n"
      "FLASER 1 3.0 1 2 0.5 1 2 0.5 2.0 h 2.0\n");
  const CarmenLog a = parse_carmen(with);
  ASSERT_TRUE(a.front_fov_rad.has_value());
  EXPECT_NEAR(*a.front_fov_rad, 3.14159, 1e-9);
  std::istringstream degrees("PARAM laser_frontlaser_fov 100 nohost 0\n");
  const CarmenLog b = parse_carmen(degrees);
  ASSERT_TRUE(b.front_fov_rad.has_value());
  EXPECT_NEAR(*b.front_fov_rad, 100.0 * std::numbers::pi / 180.0, 1e-9);
  std::istringstream without("PARAM laser_front_laser_resolution 0.5 nohost 0\n");
  EXPECT_FALSE(parse_carmen(without).front_fov_rad.has_value());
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

// No returns: the saturation value is the log's largest reading (aces was converted with a 50 m
// cap and also holds real echoes at 49.91 m and below; the full-scale SICK writes 81.91 m).
TEST(Carmen, NoReturnRangeIsTheLogsSaturationValue) {
  CarmenLog capped;
  capped.scans.push_back({});
  capped.scans.back().ranges = {1.0f, 12.5f, 48.0f, 50.0f, 50.0f};
  EXPECT_NEAR(carmen_no_return_range(capped), 49.5f, 1e-4);  // 48 m stays an echo, 50 m does not
  CarmenLog full_scale;
  full_scale.scans.push_back({});
  full_scale.scans.back().ranges = {2.0f, 81.91f};
  EXPECT_FLOAT_EQ(carmen_no_return_range(full_scale), kCarmenNoReturnRange);
  EXPECT_FLOAT_EQ(carmen_no_return_range(CarmenLog{}), kCarmenNoReturnRange);
}

TEST(Carmen, RealLogsNoReturnValues) {
  REFMAP_REQUIRE_SHARED("datasets/aces-corrected.log.gz");
  const CarmenLog aces =
      read_carmen_file(::refmap::testing::shared_path("datasets/aces-corrected.log.gz"));
  EXPECT_NEAR(carmen_no_return_range(aces), 0.99f * 50.0f, 1e-3);  // its readings stop at 50 m
}

// The real logs of the collection: 361 beams with the field of view stated (csail), 360 beams
// (freiburg-101), both at the 0.5 deg the logs' PARAM lines give as the resolution.
TEST(Carmen, RealLogsLayout) {
  REFMAP_REQUIRE_SHARED("datasets/csail-corrected.log.gz");
  REFMAP_REQUIRE_SHARED("datasets/freiburg-101-corrected.log.gz");
  const CarmenLog csail =
      read_carmen_file(::refmap::testing::shared_path("datasets/csail-corrected.log.gz"));
  ASSERT_FALSE(csail.scans.empty());
  ASSERT_EQ(csail.scans.front().ranges.size(), 361U);
  ASSERT_TRUE(csail.front_fov_rad.has_value());
  const auto c = flaser_geometry(361, *csail.front_fov_rad);
  EXPECT_NEAR(c.angle_increment, 0.5 * std::numbers::pi / 180.0, 1e-5);
  EXPECT_NEAR(c.angle(360), std::numbers::pi / 2.0, 1e-4);
  const CarmenLog freiburg =
      read_carmen_file(::refmap::testing::shared_path("datasets/freiburg-101-corrected.log.gz"));
  ASSERT_FALSE(freiburg.scans.empty());
  ASSERT_EQ(freiburg.scans.front().ranges.size(), 360U);
  EXPECT_FALSE(freiburg.front_fov_rad.has_value());
  EXPECT_NEAR(flaser_geometry(360).angle_increment, 0.5 * std::numbers::pi / 180.0, 1e-7);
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
