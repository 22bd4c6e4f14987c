// pipeline/scan_deskew.hpp: a scan swept while the sensor moves, carried into the frame of its
// first beam. The sweeps are built here from the UTM-30LX's timing (25 ms a turn, 1440 steps)
// and a wall 10 m ahead, beam by beam from the pose the sensor had when that beam was taken.
#include "pipeline/scan_deskew.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

namespace refmap::pipeline {
namespace {

constexpr double kBeamDt = 0.025 / 1440.0;  // s between steps
constexpr float kIncrement = static_cast<float>(2.0 * std::numbers::pi / 1440.0);
constexpr double kWallX = 10.0;  // m, world frame; the sensor starts at the origin facing +x

struct SensorAt {
  double x, y, yaw;  // world <- sensor when a beam is taken
};

// The sweep of a wall x = kWallX over beams first..last (angle_min 0 at beam 0, so beam b
// points at b * kIncrement - 135 deg), each beam taken from pose_at(b): the end points in that
// beam's sensor frame, as a scanner reports them.
template <typename PoseAt>
std::unique_ptr<MaskedScan> sweep(PoseAt pose_at, int first, int last) {
  auto scan = std::make_unique<MaskedScan>();
  scan->beam_time_increment_s = kBeamDt;
  scan->angle_min_rad = static_cast<float>(-0.75 * std::numbers::pi);
  scan->angle_increment_rad = kIncrement;
  scan->beam_count = 1081;
  for (int b = first; b <= last; ++b) {
    const SensorAt s = pose_at(b);
    const double bearing = s.yaw + scan->angle_min_rad + b * static_cast<double>(kIncrement);
    const double t = (kWallX - s.x) / std::cos(bearing);  // along the beam to the wall
    const double wx = s.x + t * std::cos(bearing), wy = s.y + t * std::sin(bearing);
    const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
    ScanPoint p;
    p.x_m = static_cast<float>(c * (wx - s.x) + sn * (wy - s.y));
    p.y_m = static_cast<float>(-sn * (wx - s.x) + c * (wy - s.y));
    p.beam = static_cast<std::uint16_t>(b);
    scan->points[static_cast<std::size_t>(scan->point_count++)] = p;
  }
  return scan;
}

// Beams 470..610 look at the wall within +-17 deg of straight ahead.
constexpr int kFirst = 470, kLast = 610;

double worst_offset_from_wall(const MaskedScan& scan) {
  double worst = 0.0;
  for (const ScanPoint& p : scan.mapping_points())
    worst = std::max(worst, std::abs(p.x_m - kWallX));
  return worst;
}

TEST(ScanDeskew, ASweepTakenWhileTurningLiesOnTheWallInTheFrameOfBeamZero) {
  const double omega = 45.0 * std::numbers::pi / 180.0;  // rad/s, a turn on the spot
  auto scan = sweep([&](int b) { return SensorAt{0, 0, omega * b * kBeamDt}; }, kFirst, kLast);
  // Skewed, the wall 10 m ahead seems 2 to 3 cm off at the ends of the sector.
  ASSERT_GT(worst_offset_from_wall(*scan), 0.01) << "a test that cannot fail";
  const float angle_min = scan->angle_min_rad;
  deskew(*scan, {0.0, 0.0, omega});
  EXPECT_LT(worst_offset_from_wall(*scan), 1e-4);
  // beam_angle() gives the deskewed bearing: beam b turned by omega * b * dt.
  const ScanPoint& last = scan->points[static_cast<std::size_t>(scan->point_count - 1)];
  EXPECT_NEAR(scan->beam_angle(last.beam), std::atan2(last.y_m, last.x_m), 1e-5);
  EXPECT_FLOAT_EQ(scan->angle_min_rad, angle_min);
}

TEST(ScanDeskew, ASweepTakenWhileDrivingLiesOnTheWallInTheFrameOfBeamZero) {
  const double v = 2.0;  // m/s towards the wall (fast, so the skew is far above float noise)
  auto scan = sweep([&](int b) { return SensorAt{v * b * kBeamDt, 0, 0}; }, kFirst, kLast);
  ASSERT_GT(worst_offset_from_wall(*scan), 0.01);
  deskew(*scan, {v, 0.0, 0.0});
  EXPECT_LT(worst_offset_from_wall(*scan), 1e-4);
  EXPECT_FLOAT_EQ(scan->angle_increment_rad, kIncrement) << "no turn, no change of bearing";
}

TEST(ScanDeskew, AFittedObjectMovesWithItsBeams) {
  const double omega = 1.0;  // rad/s
  auto scan = sweep([&](int b) { return SensorAt{0, 0, omega * b * kBeamDt}; }, kFirst, kLast);
  // An object fitted on beams 530..550 (skewed by about omega * 540 * dt = 0.54 deg).
  const ScanPoint& a = scan->points[530 - kFirst];
  const ScanPoint& b = scan->points[550 - kFirst];
  LineSegment o;
  o.first = {a.x_m, a.y_m};
  o.last = {b.x_m, b.y_m};
  const Eigen::Vector2f dir = (o.last - o.first).normalized();
  o.line.normal = {-dir.y(), dir.x()};
  if (o.line.normal.dot(o.first) > 0.0f) o.line.normal = -o.line.normal;  // towards the sensor
  o.line.offset = o.line.normal.dot(o.first);
  scan->objects[0] = o;
  scan->object_count = 1;
  // Where the wall really is at beams 530 and 550 (world = frame of beam 0).
  const auto on_wall = [&](int beam) {
    const double bearing =
        scan->angle_min_rad + beam * static_cast<double>(kIncrement) + omega * beam * kBeamDt;
    return Eigen::Vector2f(static_cast<float>(kWallX),
                           static_cast<float>(kWallX * std::tan(bearing)));
  };
  ASSERT_GT((o.first - on_wall(530)).norm(), 0.05) << "skewed by 9 cm";
  deskew(*scan, {0.0, 0.0, omega});
  const LineSegment& d = scan->objects[0];
  // It moves as the beam at its middle: 10 beams off, 10 * dt * omega * 10 m = 1.7 mm.
  EXPECT_LT((d.first - on_wall(530)).norm(), 2.5e-3);
  EXPECT_LT((d.last - on_wall(550)).norm(), 2.5e-3);
  EXPECT_NEAR(std::abs(d.line.normal.x()), 1.0, 1e-6) << "the wall's normal, along x";
  EXPECT_NEAR(d.line.signed_distance(d.first), 0.0, 1e-4);
  EXPECT_NEAR(d.line.signed_distance(d.last), 0.0, 1e-4);
}

TEST(ScanDeskew, IntegrateFollowsTheArcOfAConstantTwist) {
  // A quarter circle of radius 2 m: forward 1 m/s while turning 0.5 rad/s for pi seconds.
  const slam::Pose2 p = integrate({1.0, 0.0, 0.5}, std::numbers::pi);
  EXPECT_NEAR(p.x, 2.0, 1e-9);
  EXPECT_NEAR(p.y, 2.0, 1e-9);
  EXPECT_NEAR(p.yaw, std::numbers::pi / 2, 1e-9);
}

// A robot on an arc, one pose every 25 ms: pose_k = pose_0 * step^k.
slam::Pose2 on_arc(const slam::Pose2& step, int k) {
  slam::Pose2 p{1.0, -2.0, 0.3};
  for (int i = 0; i < k; ++i) p = p * step;
  return p;
}

TEST(MotionEstimate, TheTwistOverTheBaselineReproducesTheMotionBetweenScans) {
  const slam::Pose2 step{0.008, 0.001, 0.02};  // per 25 ms: 0.32 m/s, 46 deg/s
  MotionEstimate motion;
  for (int k = 0; k < MotionEstimate::kBaselineScans; ++k) {
    motion.observe(on_arc(step, k), 1000 + 25 * static_cast<std::uint64_t>(k), true);
    EXPECT_FALSE(motion.twist()) << "no estimate before the baseline is full, pose " << k;
  }
  for (int k = MotionEstimate::kBaselineScans; k < 12; ++k) {
    motion.observe(on_arc(step, k), 1000 + 25 * static_cast<std::uint64_t>(k), true);
    ASSERT_TRUE(motion.twist()) << k;
    const slam::Pose2 one = integrate(*motion.twist(), 0.025);
    EXPECT_NEAR(one.x, step.x, 1e-9) << k;
    EXPECT_NEAR(one.y, step.y, 1e-9) << k;
    EXPECT_NEAR(one.yaw, step.yaw, 1e-9) << k;
  }
}

TEST(MotionEstimate, ARejectedPoseOrAGapStartsAnew) {
  const slam::Pose2 step{0.008, 0.0, 0.02};
  MotionEstimate motion;
  std::uint64_t t = 0;
  for (int k = 0; k < 6; ++k) motion.observe(on_arc(step, k), t += 25, true);
  ASSERT_TRUE(motion.twist());
  motion.observe(on_arc(step, 6), t += 25, false);  // rejected, or a relocalisation's jump
  EXPECT_FALSE(motion.twist());
  for (int k = 7; k < 12; ++k) motion.observe(on_arc(step, k), t += 25, true);
  ASSERT_TRUE(motion.twist());
  // The robot stood unseen for a second: the scans around the gap say nothing of its motion.
  motion.observe(on_arc(step, 12), t += 1000, true);
  for (int k = 13; k < 16; ++k) {
    motion.observe(on_arc(step, k), t += 25, true);
    EXPECT_FALSE(motion.twist()) << k;
  }
  motion.observe(on_arc(step, 16), t += 25, true);
  EXPECT_TRUE(motion.twist());
}

}  // namespace
}  // namespace refmap::pipeline
