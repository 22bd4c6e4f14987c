// Sweep assembly against geometry worked out by hand: per-beam rig angles from the motor's
// readings, the frame chain of the rig, cuts at half turns, and motion compensation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "pipeline/sweep/sweep_assembler.hpp"

namespace refmap::pipeline::sweep {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRate = 10.0 * 2.0 * kPi / 60.0;  // 10 rpm in rad/s
constexpr std::int64_t kMs = 1'000'000;

// A rig read every 20 ms, turning at 10 rpm from angle 0 at t = 0.
RigAngleTrack constant_rig(double seconds) {
  RigAngleTrack track(4096);
  for (std::int64_t t = 0; t <= static_cast<std::int64_t>(seconds * 1000) * kMs; t += 20 * kMs) {
    track.add({t, kRate * static_cast<double>(t) * 1e-9});
  }
  return track;
}

// A UTM-30LX-EW scan (1081 beams, -135 to +135 deg) seeing everything at `range`.
LaserScan scan_at(std::int64_t host_ns, float range) {
  LaserScan s;
  s.host_time_ns = host_ns;
  s.beam_count = 1081;
  s.angle_min_rad = static_cast<float>(-135.0 * kPi / 180.0);
  s.angle_increment_rad = static_cast<float>(0.25 * kPi / 180.0);
  for (int b = 0; b < s.beam_count; ++b) {
    s.echo_count[static_cast<std::size_t>(b)] = 1;
    s.echoes[static_cast<std::size_t>(b)][0] = {range, 1000.0f};
  }
  return s;
}

TEST(RigAngleTrack, InterpolatesBetweenReadingsAndRefusesGapsAndTheFuture) {
  RigAngleTrack track(8, 100 * kMs);
  track.add({0, 0.0});
  track.add({20 * kMs, 0.2});
  track.add({300 * kMs, 3.0});  // 280 ms later: a gap
  EXPECT_DOUBLE_EQ(*track.angle_at(10 * kMs), 0.1);
  EXPECT_DOUBLE_EQ(*track.angle_at(20 * kMs), 0.2);
  EXPECT_FALSE(track.angle_at(100 * kMs).has_value());
  EXPECT_FALSE(track.angle_at(-1).has_value());
  EXPECT_FALSE(track.angle_at(301 * kMs).has_value());
  EXPECT_TRUE(track.covers(300 * kMs));
  EXPECT_FALSE(track.covers(301 * kMs));
  track.add({250 * kMs, 9.0});  // older than the newest: ignored
  EXPECT_EQ(track.out_of_order(), 1u);
  EXPECT_EQ(RigAngleTrack::sample_time(1000, 1600), 1300);
}

TEST(RigTransform, FrameChainByHand) {
  RigExtrinsics x;  // axis point 0.5 m above the robot origin
  const RigTransform rig(x);
  const slam::Pose2 origin{};
  auto expect_near = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    EXPECT_NEAR((a - b).norm(), 0.0, 1e-12) << a.transpose() << " vs " << b.transpose();
  };
  expect_near(rig.point(origin, 1.234, 0.0, 2.0), {2.0, 0.0, 0.5});          // along the axis
  expect_near(rig.point(origin, 0.0, kPi / 2, 2.0), {0.0, 2.0, 0.5});        // plane flat: left
  expect_near(rig.point(origin, kPi / 2, kPi / 2, 2.0), {0.0, 0.0, 2.5});    // quarter turn: up
  expect_near(rig.point({1.0, 1.0, kPi / 2}, 0.0, 0.0, 2.0), {1.0, 3.0, 0.5});  // robot turned left
  x.tilt_rad = 0.1;  // pitched up: the forward beam rises
  expect_near(RigTransform(x).point(origin, 0.0, 0.0, 1.0), {std::cos(0.1), 0.0, 0.5 + std::sin(0.1)});
  x.tilt_rad = 0.0;
  x.optical_offset = {0.0, 0.05, 0.0};
  expect_near(RigTransform(x).optical_centre(origin, kPi / 2), {0.0, 0.0, 0.55});
}

TEST(SweepAssembler, HalfTurnsAreCutOnTheAngleWithEachBeamAtItsOwnAngle) {
  const RigAngleTrack track = constant_rig(7.0);
  std::vector<Sweep> sweeps;
  SweepAssembler assembler({}, {}, [&](const Sweep& s) { sweeps.push_back(s); });
  const FixedPose still({0.0, 0.0, 0.0});
  const int scans = 6 * 40 + 20;  // 6.5 s at 40 Hz: two half turns and a bit (3 s each)
  for (int i = 0; i < scans; ++i) {
    ASSERT_EQ(assembler.add(scan_at(i * 25 * kMs, 2.0f), track, still), SweepAssembler::Placed::kAdded);
  }
  ASSERT_EQ(sweeps.size(), 2u);
  for (std::size_t k = 0; k < sweeps.size(); ++k) {
    const Sweep& s = sweeps[k];
    EXPECT_EQ(s.index, static_cast<std::int64_t>(k));
    EXPECT_GE(s.start_angle, k * kPi);
    EXPECT_LT(s.end_angle, (k + 1) * kPi);
    EXPECT_NEAR(s.end_angle - s.start_angle, kPi, 0.01);  // the whole half turn
    // 3 s of 25 ms scans, and the line a cut passes through counts in both sweeps.
    EXPECT_GE(s.lines, 120);
    EXPECT_LE(s.lines, 121);
    EXPECT_GE(s.valid_points, 120u * 1081u);
  }
  // Every point lies 2 m from the optical centre, at the angle of its own beam time.
  const Sweep& first = sweeps[0];
  const RigTransform rig({});
  for (int line : {0, 60, first.lines - 1}) {
    for (int beam : {0, 540, 1080}) {
      const SweepPoint& p = first.at(line, beam, 0);
      if (p.range == 0.0f) continue;  // the beam fell into the other sweep
      const double angle = kRate * static_cast<double>(p.time_ns) * 1e-9;
      const Eigen::Vector3d expected = rig.point({}, angle, (-135.0 + 0.25 * beam) * kPi / 180.0, 2.0);
      EXPECT_NEAR((Eigen::Vector3d(p.x, p.y, p.z) - expected).norm(), 0.0, 1e-5);
      EXPECT_EQ(p.line, line);
      EXPECT_EQ(p.beam, beam);
    }
  }
  // One scan's beams span 1.125 degrees of rig turn: its last beam is not at its first's angle.
  const SweepPoint& a = first.at(10, 0, 0);
  const SweepPoint& b = first.at(10, 1080, 0);
  EXPECT_NEAR(static_cast<double>(b.time_ns - a.time_ns) * 1e-9, 1080 * 25e-3 / 1440, 1e-9);
  EXPECT_FALSE(std::isnan(a.x));
  EXPECT_TRUE(std::isnan(first.at(10, 0, 1).x));  // no second echo: an empty slot
}

// A robot driving along x at 1 m/s: each beam's point moves with the pose at its own time.
class DrivingAlongX final : public RobotPoseSource {
 public:
  std::optional<slam::Pose2> pose_at(std::int64_t t) const override {
    return slam::Pose2{static_cast<double>(t) * 1e-9, 0.0, 0.0};
  }
};

TEST(SweepAssembler, RobotMotionDuringTheSweepIsCompensatedPerBeam) {
  const RigAngleTrack track = constant_rig(4.0);
  std::vector<Sweep> sweeps;
  SweepAssembler assembler({}, {}, [&](const Sweep& s) { sweeps.push_back(s); });
  const DrivingAlongX driving;
  for (int i = 0; i < 130; ++i) assembler.add(scan_at(i * 25 * kMs, 2.0f), track, driving);
  ASSERT_EQ(sweeps.size(), 1u);
  for (int line : {0, 50, 100}) {
    const SweepPoint& forward = sweeps[0].at(line, 540, 0);  // along the axis: x = robot x + 2
    ASSERT_GT(forward.range, 0.0f);
    EXPECT_NEAR(forward.x, static_cast<double>(forward.time_ns) * 1e-9 + 2.0, 1e-5);
    EXPECT_NEAR(forward.y, 0.0, 1e-5);
    EXPECT_NEAR(forward.z, 0.5, 1e-5);
  }
}

TEST(SweepAssembler, WaitsForTheMotorAndCountsBeamsInAGap) {
  RigAngleTrack track(64, 100 * kMs);
  track.add({0, 0.0});
  track.add({10 * kMs, 0.01});
  SweepAssembler assembler({}, {}, nullptr);
  const FixedPose still({0.0, 0.0, 0.0});
  EXPECT_EQ(assembler.add(scan_at(0, 2.0f), track, still), SweepAssembler::Placed::kWaitingForAngle);
  EXPECT_EQ(assembler.counters().scans, 0u);
  track.add({400 * kMs, 0.4});  // readings resume after 390 ms: no angle in between
  EXPECT_EQ(assembler.add(scan_at(0, 2.0f), track, still), SweepAssembler::Placed::kAdded);
  // Beams after 10 ms (beam 576 on) lie in the gap.
  EXPECT_EQ(assembler.counters().beams_without_angle, 1081u - 577u);
}

TEST(SweepOptions, BadValuesAreNamed) {
  SweepOptions o;
  EXPECT_EQ(o.validate(), "");
  o.max_lines = 0;
  EXPECT_EQ(o.validate(), "sweep.max_lines = 0: must be in [1, 4000]");
  RigExtrinsics x;
  EXPECT_EQ(x.validate(), "");
  x.tilt_rad = 0.7;
  EXPECT_EQ(x.validate(), "rig.tilt_rad = 0.7: must be in [-0.5, 0.5]");
}

}  // namespace
}  // namespace refmap::pipeline::sweep
