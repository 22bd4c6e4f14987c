// Which sweeps the 3D history keeps and when the robot has stopped (key_sweeps.hpp), on sweep
// origins worked by hand: a rig whose optical centre is 0.1 m off its axis alternates between
// two centres 0.2 m apart, one per half turn.
#include "pipeline/pipeline3d/key_sweeps.hpp"

#include <gtest/gtest.h>

namespace refmap::pipeline {
namespace {

TEST(KeySweeps, EachHalfOfTheTurnIsComparedWithItsOwnLastKeptSweep) {
  KeySweeps keys(0.05);
  const Eigen::Vector3d even(1.0, 0.1, 0.5), odd(1.0, -0.1, 0.5);
  EXPECT_TRUE(keys.add(0, even).keep);
  EXPECT_TRUE(keys.add(1, odd).keep)
      << "0.2 m from the even half's centre, but the first of its half";
  const KeySweeps::Decision stop = keys.add(2, even);
  EXPECT_FALSE(stop.keep);
  EXPECT_TRUE(stop.stopped) << "the first sweep from a viewpoint the history has";
  const KeySweeps::Decision still = keys.add(3, odd + Eigen::Vector3d(0.01, 0.0, 0.0));
  EXPECT_FALSE(still.keep);
  EXPECT_FALSE(still.stopped) << "one stop, one signal";
  EXPECT_TRUE(keys.standing());
  EXPECT_EQ(keys.skipped(), 2u);
}

TEST(KeySweeps, ARobotThatMovesOnIsKeptAndCanStopAgain) {
  KeySweeps keys(0.05);
  EXPECT_TRUE(keys.add(0, {0.0, 0.0, 0.5}).keep);
  EXPECT_TRUE(keys.add(1, {0.0, 0.0, 0.5}).keep);
  EXPECT_TRUE(keys.add(2, {0.0, 0.0, 0.5}).stopped);
  // Driving on at 0.1 m per half turn: every sweep is 0.2 m from the last kept one of its half.
  for (std::int64_t i = 3; i < 8; ++i) {
    const KeySweeps::Decision d = keys.add(i, {0.1 * static_cast<double>(i - 2), 0.0, 0.5});
    EXPECT_TRUE(d.keep) << i;
    EXPECT_FALSE(d.stopped) << i;
  }
  EXPECT_FALSE(keys.standing());
  EXPECT_TRUE(keys.add(8, {0.5, 0.0, 0.5}).keep) << "0.1 m from sweep 6's";
  EXPECT_TRUE(keys.add(9, {0.5, 0.0, 0.5}).stopped) << "where sweep 7 was: stopped again";
}

TEST(KeySweeps, ACreepingRobotIsKeptOnceItHasMovedTheSpacing) {
  // 2 cm per half turn: each half's sweeps are 4 cm apart, under the 5 cm spacing, so every other
  // sweep of a half is dropped until the robot is 5 cm from that half's last kept one.
  KeySweeps keys(0.05);
  int kept = 0;
  for (std::int64_t i = 0; i < 20; ++i)
    kept += keys.add(i, {0.02 * static_cast<double>(i), 0.0, 0.5}).keep ? 1 : 0;
  // Per half: positions 0, 4, 8, ... cm (even) and 2, 6, ... cm (odd); kept at 0, 8, 16, ...
  // (the first at least 5 cm on): 5 of 10 per half.
  EXPECT_EQ(kept, 10);
}

}  // namespace
}  // namespace refmap::pipeline
