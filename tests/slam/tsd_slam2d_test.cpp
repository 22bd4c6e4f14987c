#include "slam/tsd_slam2d.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/slam/synthetic_room.hpp"

namespace refmap::slam {
namespace {

TEST(TsdSlam2d, TracksASmoothTrajectory) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2d slam(TsdSlam2dOptions{}, beams);
  Pose2 truth;
  int pushes = 0;
  for (int k = 0; k < 80; ++k) {
    truth = Pose2{0.03 * k, 0.01 * k * std::sin(0.1 * k), 0.02 * k};
    const ScanResult r = slam.process(testing::scan(walls, truth, beams));
    EXPECT_TRUE(r.accepted) << "scan " << k;
    pushes += r.pushed ? 1 : 0;
    if (k > 0) {
      EXPECT_GT(r.raycast_us + r.registration_us, 0);
      EXPECT_GT(r.iterations, 0);
    }
  }
  EXPECT_NEAR(slam.pose().x, truth.x, 0.02);
  EXPECT_NEAR(slam.pose().y, truth.y, 0.02);
  EXPECT_NEAR(wrap_angle(slam.pose().yaw - truth.yaw), 0.0, 0.005);
  EXPECT_EQ(slam.rejected(), 0);
  EXPECT_EQ(slam.scans(), 80);
  // 3 cm and 1.1 deg per scan: below the 5 cm / 2 deg push thresholds every other scan.
  EXPECT_LT(pushes, 60);
  EXPECT_GT(pushes, 30);
}

// The model is raycast again only after a push (the map changed) or a large predicted move.
TEST(TsdSlam2d, ReusesTheModelUntilTheMapChanges) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2d slam(TsdSlam2dOptions{}, beams);
  slam.process(testing::scan(walls, {}, beams));
  // Still: nothing pushed after the first scan, so the second scan's model serves the rest.
  const ScanResult second = slam.process(testing::scan(walls, {}, beams));
  EXPECT_FALSE(second.model_reused);
  EXPECT_FALSE(second.pushed);
  for (int k = 0; k < 3; ++k) {
    const ScanResult r = slam.process(testing::scan(walls, {}, beams));
    EXPECT_TRUE(r.model_reused) << "scan " << k;
    EXPECT_EQ(r.raycast_us, 0);
    EXPECT_TRUE(r.accepted);
  }
  // A push marks the model stale: the scan after it raycasts.
  const ScanResult moved = slam.process(testing::scan(walls, {0.06, 0.0, 0.0}, beams));
  EXPECT_TRUE(moved.accepted);
  EXPECT_TRUE(moved.pushed);
  const ScanResult after = slam.process(testing::scan(walls, {0.06, 0.0, 0.0}, beams));
  EXPECT_FALSE(after.model_reused);
  EXPECT_NEAR(after.pose.x, 0.06, 0.005);
}

TEST(TsdSlam2d, ImplausibleJumpIsRejectedAndCounted) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2dOptions o;
  // The limits judge the ICP refinement from where it started (thesis appendix A, applied as in
  // tsd_slam2d.hpp). Without the coarse search the ICP starts at the prediction, so matching the
  // jump below means a 0.67 m refinement: implausible against a 0.2 m limit.
  o.max_correction_translation = 0.2f;
  o.registration.coarse = CoarseSearchMode::kNever;
  // The local registration's limits alone: with the wide search (issue 14) the rejected scan is
  // searched again and the genuine jump found (tsd_slam2d_recovery_test.cpp).
  o.wide_search.enabled = false;
  TsdSlam2d slam(o, beams);
  slam.process(testing::scan(walls, {}, beams));
  slam.process(testing::scan(walls, {0.02, 0.0, 0.0}, beams));
  const ScanResult jump = slam.process(testing::scan(walls, {0.6, 0.3, 0.0}, beams));
  EXPECT_FALSE(jump.accepted);
  EXPECT_FALSE(jump.pushed);
  EXPECT_EQ(slam.rejected(), 1);
  // The published pose is the prediction (constant velocity), not the rejected match.
  EXPECT_NEAR(jump.pose.x, jump.prediction.x, 1e-9);
  EXPECT_NEAR(jump.pose.x, 0.04, 0.01);
}

TEST(TsdSlam2d, SinRotationLimit) {
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2dOptions o;
  o.max_correction_sin_rotation = 0.1f;              // about 5.7 deg
  o.registration.coarse = CoarseSearchMode::kNever;  // the ICP starts at the prediction
  o.wide_search.enabled = false;  // the local limits alone (the wide search would find the turn)
  TsdSlam2d slam(o, beams);
  slam.process(testing::scan(walls, {}, beams));
  EXPECT_TRUE(slam.process(testing::scan(walls, {0.0, 0.0, 0.05}, beams)).accepted);
  EXPECT_FALSE(slam.process(testing::scan(walls, {0.0, 0.0, 0.45}, beams)).accepted);
  EXPECT_EQ(slam.rejected(), 1);
}

TEST(TsdSlam2d, ALargeGenuineMotionFoundByTheCoarseSearchIsAccepted) {
  // The same 0.67 m jump with the coarse search: the ICP refines the coarse pose by little, so
  // the thesis' limits hold although the motion exceeds them (sparse logs move ~1 m a scan).
  const auto walls = testing::room();
  const BeamGeometry beams;
  TsdSlam2dOptions o;
  o.max_correction_translation = 0.2f;
  o.registration.coarse = CoarseSearchMode::kAlways;
  TsdSlam2d slam(o, beams);
  slam.process(testing::scan(walls, {}, beams));
  slam.process(testing::scan(walls, {0.02, 0.0, 0.0}, beams));
  const ScanResult jump = slam.process(testing::scan(walls, {0.6, 0.3, 0.0}, beams));
  EXPECT_TRUE(jump.accepted);
  EXPECT_NEAR(jump.pose.x, 0.6, 0.03);
  EXPECT_NEAR(jump.pose.y, 0.3, 0.03);
  EXPECT_EQ(slam.rejected(), 0);
}

// The Intel log's first motion (refmap-eval carmen): the robot turns on the spot in a corridor
// whose ends are out of range, 35 deg at the first scan (more than the thesis' sin 0.5 limit
// from the still prediction), then 30 deg a scan. The young map knows the walls only where the
// first scan saw them, so the inlier count favours sliding along the corridor; the scans carry
// no information along it and the motion prior (no translation) must decide: every scan
// accepted, none rejected, at the true pose (known from the construction).
TEST(TsdSlam2d, TurningOnTheSpotInACorridorIsNeitherRejectedNorSlid) {
  const std::vector<testing::Wall> walls{{{-30, -1}, {30, -1}}, {{-30, 1}, {30, 1}}};
  BeamGeometry beams;  // a CARMEN FLASER scan: 181 beams over 180 deg, 8 m range here
  beams.angle_min = -1.5707963f;
  beams.angle_increment = 0.0174533f;
  beams.count = 181;
  beams.max_range = 8.0f;
  TsdSlam2dOptions o;  // as refmap-eval carmen_slam_options()
  o.registration.coarse = CoarseSearchMode::kAlways;
  o.model_angle_margin = 0.7f;
  o.model_oversampling = 2;
  o.motion_damping = 0.5f;
  TsdSlam2d slam(o, beams);
  const double yaws[] = {0.0, -0.61, -1.13, -1.66};  // 0, -35, -65, -95 deg
  for (const double yaw : yaws) {
    const Pose2 truth{0.0, 0.0, yaw};
    const ScanResult r = slam.process(testing::scan(walls, truth, beams));
    EXPECT_TRUE(r.accepted) << "yaw " << yaw;
    // Along the corridor the pose follows the damped motion prior: it drifts by a few
    // centimetres (5.2 cm after the third turn), where the failure slides 0.67 m.
    EXPECT_NEAR(r.pose.x, truth.x, 0.10) << "yaw " << yaw << " held " << r.degenerate_held;
    EXPECT_NEAR(r.pose.y, truth.y, 0.02) << "yaw " << yaw;
    EXPECT_NEAR(wrap_angle(r.pose.yaw - truth.yaw), 0.0, 0.01) << "yaw " << yaw;
  }
  EXPECT_EQ(slam.rejected(), 0);
}

TEST(TsdSlam2d, RangeFilterDropsPointsOutsideLimits) {
  TsdSlam2dOptions o;
  o.max_range = 3.0f;
  TsdSlam2d slam(o, BeamGeometry{});
  const std::vector<Eigen::Vector2f> pts{{5.0f, 0.0f}, {0.0f, 4.0f}};
  const ScanResult r = slam.process(pts);
  EXPECT_TRUE(r.pushed);
  EXPECT_EQ(slam.map().allocated_tiles(), 0U);  // nothing within range: nothing written
}

}  // namespace
}  // namespace refmap::slam
