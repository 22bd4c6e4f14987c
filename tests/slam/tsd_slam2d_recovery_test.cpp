// Issue 14: the registration recovers (wide search, relocalisation, lost-track accounting) and a
// featureless corridor does not slide. Ground truth: the synthetic worlds' construction.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "slam/tsd_slam2d.hpp"
#include "tests/slam/synthetic_room.hpp"

namespace refmap::slam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A post 0.35 m around the sensor fills the whole view: its arc fits no wall of the room.
std::vector<testing::Wall> post_around_the_sensor() {
  std::vector<testing::Wall> w;
  const int n = 36;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * i / n, b = 2.0 * std::numbers::pi * (i + 1) / n;
    w.push_back(
        {{0.35 * std::cos(a), 0.35 * std::sin(a)}, {0.35 * std::cos(b), 0.35 * std::sin(b)}});
  }
  return w;
}

// The robot stands still (the prediction is its pose), then is carried 1.5 m and turned 60 deg
// between two scans (a kidnapping, or a computer too busy to take the scans in between): the
// prediction is stale, the 1.5 m / 45 deg coarse search of the local registration does not
// reach the pose; the wide search (2 m / 90 deg) must find it and the pose must be the truth.
TEST(TsdSlam2dRecovery, RecoversFromAJumpOfOneAndAHalfMetresAndSixtyDegrees) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2d slam(TsdSlam2dOptions{}, beams);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(slam.process(testing::scan(walls, {}, beams)).accepted);
  EXPECT_EQ(slam.wide_searches(), 0);  // a good local fit pays nothing

  const Pose2 jumped{0.9, -1.2, 60.0 * kDeg};  // |t| = 1.5 m
  const ScanResult r = slam.process(testing::scan(walls, jumped, beams));
  EXPECT_TRUE(r.wide_search);
  EXPECT_TRUE(r.relocalised);
  ASSERT_TRUE(r.accepted);
  EXPECT_NEAR(r.pose.x, jumped.x, 0.03);
  EXPECT_NEAR(r.pose.y, jumped.y, 0.03);
  EXPECT_NEAR(wrap_angle(r.pose.yaw - jumped.yaw), 0.0, 0.5 * kDeg);
  EXPECT_EQ(slam.rejected(), 0);
  EXPECT_EQ(slam.relocalisations(), 1);
  EXPECT_EQ(slam.wide_searches(), 1);

  // Tracking continues from the found pose on the local path.
  const Pose2 next{0.95, -1.2, 61.0 * kDeg};
  const ScanResult n = slam.process(testing::scan(walls, next, beams));
  EXPECT_TRUE(n.accepted);
  EXPECT_FALSE(n.wide_search);
  EXPECT_NEAR(n.pose.x, next.x, 0.03);
  EXPECT_NEAR(n.pose.y, next.y, 0.03);
}

// Scans that match nothing (a post around the sensor fills the view) are rejected; the third
// in a row loses the track (reported once, with its reason), every one of them is searched
// wide, and the first good scan relocalises and recovers the track (reported once).
TEST(TsdSlam2dRecovery, CountsRejectionsWideSearchesAndTheLostTrack) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2dOptions o;
  o.wide_search.lost_after_rejections = 3;
  TsdSlam2d slam(o, beams);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(slam.process(testing::scan(walls, {}, beams)).accepted);

  const auto blocked = post_around_the_sensor();
  int lost_reports = 0;
  for (int k = 0; k < 4; ++k) {
    const ScanResult r = slam.process(testing::scan(blocked, {}, beams));
    EXPECT_FALSE(r.accepted) << "scan " << k;
    EXPECT_TRUE(r.wide_search) << "scan " << k;
    EXPECT_FALSE(r.track_recovered);
    if (r.track_lost) {
      ++lost_reports;
      EXPECT_EQ(k, 2);  // the third consecutive rejection
      EXPECT_EQ(r.lost_reason, LostReason::kRejections);
    }
  }
  EXPECT_EQ(lost_reports, 1);
  EXPECT_TRUE(slam.lost());
  EXPECT_EQ(slam.rejected(), 4);
  EXPECT_EQ(slam.wide_searches(), 4);
  EXPECT_EQ(slam.relocalisations(), 0);

  // While lost every scan is searched wide, also one the local registration would take.
  const Pose2 back{0.2, 0.1, 5.0 * kDeg};
  const ScanResult r = slam.process(testing::scan(walls, back, beams));
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.wide_search);
  EXPECT_TRUE(r.track_recovered);
  EXPECT_FALSE(r.track_lost);
  EXPECT_FALSE(slam.lost());
  EXPECT_NEAR(r.pose.x, back.x, 0.03);
  EXPECT_NEAR(r.pose.y, back.y, 0.03);
  EXPECT_EQ(slam.wide_searches(), 5);
  EXPECT_EQ(slam.rejected(), 4);
}

// Without the wide search the same jump is lost: the test above is not won by the local path.
TEST(TsdSlam2dRecovery, TheJumpIsBeyondTheLocalRegistration) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2dOptions o;
  o.wide_search.enabled = false;
  TsdSlam2d slam(o, beams);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(slam.process(testing::scan(walls, {}, beams)).accepted);
  const Pose2 jumped{0.9, -1.2, 60.0 * kDeg};
  const ScanResult r = slam.process(testing::scan(walls, jumped, beams));
  EXPECT_FALSE(r.wide_search);
  const bool found = r.accepted && std::hypot(r.pose.x - jumped.x, r.pose.y - jumped.y) < 0.1;
  EXPECT_FALSE(found);
  EXPECT_EQ(slam.wide_searches(), 0);
}

// The wide search's window widens with the time since the last accepted scan, in units of the
// usual interval, up to its bound: at one interval it is the configured 2 m.
TEST(TsdSlam2dRecovery, WindowWidensWithTheTimeSinceTheLastAcceptedScan) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2dOptions o;
  o.wide_search.lost_after_rejections = 100;
  o.wide_search.lost_after_s = 1000.0f;
  TsdSlam2d slam(o, beams);
  double t = 0.0;
  for (int k = 0; k < 3; ++k, t += 0.1) {
    ASSERT_TRUE(slam.process(testing::scan(walls, {}, beams), t).accepted);
  }
  const auto blocked = post_around_the_sensor();
  const float expected[] = {2.0f, 2.0f * 2.0f, 4.0f};  // 1, 2, 3 intervals; bound 4 m
  for (const float w : expected) {
    const ScanResult r = slam.process(testing::scan(blocked, {}, beams), t);
    t += 0.1;
    ASSERT_TRUE(r.wide_search);
    EXPECT_NEAR(r.wide_window_translation, w, 1e-3);
  }
}

// A 2 m wide corridor whose only feature is a niche near the start, seen by a scanner of 8 m
// range; the robot drives along it at a constant 0.3 m per scan. Beyond the niche's reach the
// scans say nothing along the corridor: the registration must see that from its own normal
// matrix (the weakest stiffness is tiny) and keep the motion prior (constant velocity, which is
// the true motion here) there instead of sliding to where the points fit the map's known extent.
TEST(TsdSlam2dRecovery, AFeaturelessCorridorDoesNotSlide) {
  const std::vector<testing::Wall> walls{
      {{-1, -1}, {60, -1}},   {{-1, 1}, {1, 1}},   {{1, 1}, {1, 1.4}}, {{1, 1.4}, {1.6, 1.4}},
      {{1.6, 1.4}, {1.6, 1}}, {{1.6, 1}, {60, 1}}, {{-1, -1}, {-1, 1}}};
  BeamGeometry beams;
  beams.max_range = 8.0f;
  TsdSlam2dOptions o;
  o.max_range = 8.0f;
  TsdSlam2d slam(o, beams);
  int weak = 0;
  for (int k = 0; k < 80; ++k) {  // to x = 23.7 m: inside the default 51.2 m map
    const Pose2 truth{0.3 * k, 0.0, 0.0};
    const ScanResult r = slam.process(testing::scan(walls, truth, beams));
    EXPECT_TRUE(r.accepted) << "scan " << k;
    EXPECT_NEAR(r.pose.y, truth.y, 0.02) << "scan " << k;
    EXPECT_NEAR(wrap_angle(r.pose.yaw), 0.0, 0.5 * kDeg) << "scan " << k;
    if (truth.x > 12.0) {  // the niche and the end wall out of range
      EXPECT_LT(r.stiffness_ratio, o.registration.degenerate_ratio) << "scan " << k;
      weak += 1;
    }
    EXPECT_NEAR(r.pose.x, truth.x, 0.10) << "scan " << k;
  }
  EXPECT_GT(weak, 30);
  EXPECT_EQ(slam.rejected(), 0);
}

}  // namespace
}  // namespace refmap::slam
