// Rigid 2D alignment of an estimated trajectory to ground truth (least squares, no scale), and
// the absolute trajectory error after it.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

namespace refmap::eval {

// scene <- map: q = R p + t.
struct Rigid2 {
  double yaw = 0.0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  Eigen::Vector2d apply(const Eigen::Vector2d& p) const;
  Rigid2 inverse() const;
};

// The transform minimising sum |R p_i + t - q_i|^2 (closed form: centroids, then the angle
// from the cross-covariance). Needs at least one pair; with one pair the yaw is 0.
Rigid2 align_rigid(std::span<const Eigen::Vector2d> estimated, std::span<const Eigen::Vector2d> truth);

struct TrajectoryError {
  double rmse_m = 0.0;
  double max_m = 0.0;
  std::size_t pairs = 0;
};
TrajectoryError absolute_trajectory_error(std::span<const Eigen::Vector2d> estimated,
                                          std::span<const Eigen::Vector2d> truth,
                                          const Rigid2& scene_from_map);

}  // namespace refmap::eval
