// MotorRigAngle: the rig angle of a motor-driven rig from one shaft sample per scan
// (docs/simulator-3d.md, "Driven by the motor emulator"), against a scripted shaft whose angle
// is known at every sample.
#include <gtest/gtest.h>

#include <numbers>

#include "tools/sim/world3d/motor_rig_angle.hpp"

namespace refmap::sim3d {
namespace {

constexpr double kScan = 0.025;                        // s of scene time per scan
constexpr double kRate = 10.0 * 2.0 * std::numbers::pi / 60.0;  // 10 rpm in rad/s

// Scans k_from..k_to-1 rendered while the shaft turns at 10 rpm from 0 (scene time = host time).
void turn(MotorRigAngle& rig, double& shaft, int k_from, int k_to) {
  for (int k = k_from; k < k_to; ++k) {
    shaft = kRate * k * kScan;
    rig.begin_scan(k * kScan);
  }
}

TEST(MotorRigAngle, BeforeAnySampleItIsTheStartAngleAndTheShaftNow) {
  double shaft = 0.3;
  const MotorRigAngle rig([&] { return shaft; }, 0.5);
  EXPECT_DOUBLE_EQ(rig.angle_at(7.0), 0.8);
  shaft = 0.4;
  EXPECT_DOUBLE_EQ(rig.angle_at(7.0), 0.9);
  EXPECT_EQ(rig.rate_radps(), 0.0);
}

TEST(MotorRigAngle, ASteadyShaftGivesItsRateInsideTheScan) {
  double shaft = 0.0;
  MotorRigAngle rig([&] { return shaft; }, 0.0);
  for (int k = 0; k < 10; ++k) {
    shaft = kRate * k * kScan;
    rig.begin_scan(k * kScan);
    EXPECT_NEAR(rig.angle_at(k * kScan), shaft, 1e-12);
    if (k >= 1) {
      EXPECT_NEAR(rig.rate_radps(), kRate, 1e-9);
      // The last beam, 18.75 ms into the scan.
      EXPECT_NEAR(rig.angle_at(k * kScan + 0.01875), kRate * (k * kScan + 0.01875), 1e-9);
    }
  }
}

TEST(MotorRigAngle, AStoppedShaftStopsTheRigOnceTheWindowHasPassed) {
  double shaft = 0.0;
  MotorRigAngle rig([&] { return shaft; }, 0.0);
  turn(rig, shaft, 0, 6);
  int k = 6;
  const double stopped = shaft;
  for (int n = 0; n < 4; ++n, ++k) rig.begin_scan(k * kScan);  // four samples fill the window
  EXPECT_EQ(rig.rate_radps(), 0.0);
  EXPECT_EQ(rig.angle_at(k * kScan), stopped);
  EXPECT_EQ(rig.angle_at(k * kScan + 0.01875), stopped);
}

TEST(MotorRigAngle, SceneTimeRestartingForgetsTheHistory) {
  double shaft = 0.0;
  MotorRigAngle rig([&] { return shaft; }, 0.0);
  turn(rig, shaft, 0, 5);
  shaft = 5.0;
  rig.begin_scan(0.0);  // a new session: scene time 0 again
  EXPECT_EQ(rig.rate_radps(), 0.0);
  EXPECT_DOUBLE_EQ(rig.angle_at(0.01), 5.0);
}

TEST(MotorRigAngle, AHeldSceneTimeStillFollowsTheShaft) {
  double shaft = 1.0;
  MotorRigAngle rig([&] { return shaft; }, 0.0);
  rig.begin_scan(14.0);
  shaft = 1.2;
  rig.begin_scan(14.0);  // the trajectory's end held: the same scene time, a newer shaft angle
  EXPECT_DOUBLE_EQ(rig.angle_at(14.0), 1.2);
}

}  // namespace
}  // namespace refmap::sim3d
