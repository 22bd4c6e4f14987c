#include "pipeline/loop_closure.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace refmap::pipeline {
namespace {

// Feeds the positions, returns the events.
std::vector<LoopClosureEvent> run(LoopClosureDetector& detector,
                                  const std::vector<Eigen::Vector3d>& path) {
  std::vector<LoopClosureEvent> events;
  for (const auto& p : path) {
    if (auto e = detector.add(p)) events.push_back(*e);
  }
  return events;
}

// A 5 m square from the origin, counter-clockwise, 2 cm a pose (1000 poses a lap), with 1 cm of
// deterministic jitter on each axis.
std::vector<Eigen::Vector3d> square_laps(int laps) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);
  const Eigen::Vector3d corners[] = {{0, 0, 0}, {5, 0, 0}, {5, 5, 0}, {0, 5, 0}};
  std::vector<Eigen::Vector3d> path;
  for (int lap = 0; lap < laps; ++lap) {
    for (int side = 0; side < 4; ++side) {
      const Eigen::Vector3d& a = corners[side];
      const Eigen::Vector3d& b = corners[(side + 1) % 4];
      for (int k = 0; k < 250; ++k) {
        path.push_back(a + (b - a) * (k / 250.0) + Eigen::Vector3d(jitter(rng), jitter(rng), 0));
      }
    }
  }
  return path;
}

TEST(LoopClosure, SquareLoopTriggersOncePerLap) {
  LoopClosureDetector detector;
  const auto events = run(detector, square_laps(4));
  ASSERT_EQ(events.size(), 4U);
  // Lap 1 closes when it comes down the last side to within 0.5 m of the start, pose 975.
  EXPECT_NEAR(static_cast<double>(events[0].pose_index), 975.0, 3.0);
  EXPECT_LE(events[0].matched_index, 3U);
  EXPECT_FALSE(events[0].repeat_lap);
  EXPECT_LE((events[0].position - events[0].matched_position).cwiseAbs().maxCoeff(), 0.5);
  // Then near the same place once a lap, however long the robot follows its old path (the lap
  // rule fires on entering the radius around where lap 1 closed, so about 25 poses earlier).
  for (std::size_t k = 1; k < events.size(); ++k) {
    EXPECT_NEAR(static_cast<double>(events[k].pose_index), 975.0 + 1000.0 * static_cast<double>(k),
                30.0);
    EXPECT_TRUE(events[k].repeat_lap);
    EXPECT_LE((events[k].position - events[0].position).cwiseAbs().maxCoeff(), 0.5);
  }
  EXPECT_EQ(detector.triggers(), 4U);
  EXPECT_EQ(detector.poses(), 4000U);
  // Thinned: about one key per 5 cm of the 80 m driven.
  EXPECT_LT(detector.keyframes(), 2000U);
}

TEST(LoopClosure, StandingStillNeverTriggers) {
  LoopClosureDetector detector;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jitter(-0.005, 0.005);
  std::vector<Eigen::Vector3d> path;
  for (int k = 0; k < 5000; ++k) path.emplace_back(1.0 + jitter(rng), 2.0 + jitter(rng), 0.0);
  EXPECT_TRUE(run(detector, path).empty());
  EXPECT_EQ(detector.keyframes(), 1U);
}

TEST(LoopClosure, LingeringNearAnOldPoseTriggersOnce) {
  LoopClosureDetector detector;
  auto path = square_laps(1);
  path.resize(990);  // back near the start
  // Then 3000 poses circling 20 cm around a point 10 cm from the start.
  for (int k = 0; k < 3000; ++k) {
    const double a = 0.01 * k;
    path.emplace_back(0.1 + 0.2 * std::cos(a), 0.2 * std::sin(a), 0.0);
  }
  const auto events = run(detector, path);
  ASSERT_EQ(events.size(), 1U);
  EXPECT_NEAR(static_cast<double>(events[0].pose_index), 975.0, 3.0);
}

TEST(LoopClosure, FigureEightTriggersAtTheCrossing) {
  // Lemniscate of Gerono, x = 4 sin t, y = 4 sin t cos t: the branches cross at right angles at
  // the origin (t = 0 and pi). From the tip of the left lobe (t = -pi/2) once round, stopping
  // short of the start so that only the crossing closes a loop.
  LoopClosureDetector detector;
  std::vector<Eigen::Vector3d> path;
  const double dt = 2.0 * std::numbers::pi / 2000.0;
  for (double t = -std::numbers::pi / 2; t < 1.5 * std::numbers::pi - 0.5; t += dt) {
    path.emplace_back(4.0 * std::sin(t), 4.0 * std::sin(t) * std::cos(t), 0.0);
  }
  const auto events = run(detector, path);
  ASSERT_EQ(events.size(), 1U);
  const auto& e = events[0];
  EXPECT_LE(e.position.cwiseAbs().maxCoeff(), 0.55);  // at the crossing
  EXPECT_LE(e.matched_position.cwiseAbs().maxCoeff(), 0.55);
  EXPECT_NEAR(static_cast<double>(e.matched_index), 500.0, 60.0);  // the first pass, t = 0
  EXPECT_NEAR(static_cast<double>(e.pose_index), 1500.0, 60.0);    // the second, t = pi

  // Going on, the robot is back at its start (a new return); from there it follows its old
  // path, so the crossing, passed a third time, does not trigger again.
  path.clear();
  for (double t = 1.5 * std::numbers::pi - 0.5; t < 2.0 * std::numbers::pi + 0.5; t += dt) {
    path.emplace_back(4.0 * std::sin(t), 4.0 * std::sin(t) * std::cos(t), 0.0);
  }
  const auto more = run(detector, path);
  ASSERT_EQ(more.size(), 1U);
  EXPECT_LE((more[0].position - Eigen::Vector3d(-4.0, 0.0, 0.0)).cwiseAbs().maxCoeff(), 0.55);
  EXPECT_LE(more[0].matched_index, 3U);
}

TEST(LoopClosure, ZCountsLikeXAndY) {
  // A loop on two floors: back over the start but 2 m higher is no return.
  LoopClosureDetector detector;
  auto path = square_laps(1);
  for (auto& p : path) p.z() = 2.0 * static_cast<double>(&p - path.data()) / 1000.0;
  EXPECT_TRUE(run(detector, path).empty());
}

TEST(LoopClosure, OptionsAndReset) {
  EXPECT_TRUE(LoopClosureOptions{}.validate().empty());
  LoopClosureOptions bad;
  bad.radius_m = 0.0;
  EXPECT_FALSE(bad.validate().empty());
  bad = {};
  bad.rearm_distance_m = 0.2;  // below the radius: it would re-arm inside the neighbourhood
  EXPECT_FALSE(bad.validate().empty());
  bad = {};
  bad.keyframe_spacing_m = 0.4;
  EXPECT_FALSE(bad.validate().empty());
  bad = {};
  bad.min_pose_gap = 0;
  EXPECT_FALSE(bad.validate().empty());

  LoopClosureDetector detector;
  EXPECT_EQ(run(detector, square_laps(2)).size(), 2U);
  detector.reset();
  EXPECT_EQ(detector.poses(), 0U);
  EXPECT_EQ(detector.keyframes(), 0U);
  EXPECT_FALSE(detector.add(Eigen::Vector3d(std::nan(""), 0.0, 0.0)));
  EXPECT_EQ(detector.poses(), 0U);
  EXPECT_EQ(run(detector, square_laps(2)).size(), 2U);  // the same again: deterministic

  // A shorter gap closes smaller loops; the 2D overload takes SLAM poses.
  LoopClosureOptions quick;
  quick.min_pose_gap = 100;
  LoopClosureDetector small(quick);
  int n = 0;
  for (int k = 0; k < 600; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 200.0;  // 1 m circle, 200 poses a lap
    n += small.add(slam::Pose2{std::cos(a), std::sin(a), a}) ? 1 : 0;
  }
  EXPECT_EQ(n, 3);  // three laps, three closures
}

}  // namespace
}  // namespace refmap::pipeline
