#include "tools/eval/alignment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace refmap::eval {
namespace {

TEST(Alignment, RecoversAKnownRigidTransform) {
  const Rigid2 truth_from_est{0.7, {1.5, -2.0}};
  std::vector<Eigen::Vector2d> est, truth;
  for (int i = 0; i < 50; ++i) {
    est.emplace_back(0.1 * i, std::sin(0.2 * i));
    truth.push_back(truth_from_est.apply(est.back()));
  }
  const Rigid2 found = align_rigid(est, truth);
  EXPECT_NEAR(found.yaw, 0.7, 1e-9);
  EXPECT_NEAR(found.t.x(), 1.5, 1e-9);
  EXPECT_NEAR(found.t.y(), -2.0, 1e-9);
  const TrajectoryError e = absolute_trajectory_error(est, truth, found);
  EXPECT_NEAR(e.rmse_m, 0.0, 1e-9);
  EXPECT_EQ(e.pairs, 50u);
}

TEST(Alignment, ErrorOfAKnownOffsetAfterAlignment) {
  // Truth is a square; the estimate has one corner 0.1 m off: alignment spreads it, so the RMSE
  // is below the offset but not zero, and the max error is below 0.1 m too.
  std::vector<Eigen::Vector2d> truth{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::vector<Eigen::Vector2d> est = truth;
  est[2] += Eigen::Vector2d(0.1, 0.0);
  const Rigid2 found = align_rigid(est, truth);
  const TrajectoryError e = absolute_trajectory_error(est, truth, found);
  EXPECT_GT(e.rmse_m, 0.01);
  EXPECT_LT(e.rmse_m, 0.05);
  EXPECT_LT(e.max_m, 0.1);
}

TEST(Alignment, InverseUndoesApply) {
  const Rigid2 t{-2.1, {0.3, 4.0}};
  const Eigen::Vector2d p(1.2, -0.7);
  const Eigen::Vector2d back = t.inverse().apply(t.apply(p));
  EXPECT_NEAR(back.x(), p.x(), 1e-12);
  EXPECT_NEAR(back.y(), p.y(), 1e-12);
}

}  // namespace
}  // namespace refmap::eval
