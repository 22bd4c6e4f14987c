#include "tools/eval/alignment.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::eval {

Eigen::Vector2d Rigid2::apply(const Eigen::Vector2d& p) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * p.x() - s * p.y() + t.x(), s * p.x() + c * p.y() + t.y()};
}

Rigid2 Rigid2::inverse() const {
  Rigid2 inv;
  inv.yaw = -yaw;
  const double c = std::cos(-yaw), s = std::sin(-yaw);
  inv.t = -Eigen::Vector2d(c * t.x() - s * t.y(), s * t.x() + c * t.y());
  return inv;
}

Rigid2 align_rigid(std::span<const Eigen::Vector2d> p, std::span<const Eigen::Vector2d> q) {
  const std::size_t n = std::min(p.size(), q.size());
  Rigid2 out;
  if (n == 0) return out;
  Eigen::Vector2d pc = Eigen::Vector2d::Zero(), qc = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    pc += p[i];
    qc += q[i];
  }
  pc /= static_cast<double>(n);
  qc /= static_cast<double>(n);
  double sxx = 0, sxy = 0, syx = 0, syy = 0;  // cross-covariance of the centred sets
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = p[i] - pc, b = q[i] - qc;
    sxx += a.x() * b.x();
    sxy += a.x() * b.y();
    syx += a.y() * b.x();
    syy += a.y() * b.y();
  }
  out.yaw = (n > 1) ? std::atan2(sxy - syx, sxx + syy) : 0.0;
  Rigid2 rotation_only{out.yaw, Eigen::Vector2d::Zero()};
  out.t = qc - rotation_only.apply(pc);
  return out;
}

TrajectoryError absolute_trajectory_error(std::span<const Eigen::Vector2d> p,
                                          std::span<const Eigen::Vector2d> q,
                                          const Rigid2& scene_from_map) {
  TrajectoryError e;
  e.pairs = std::min(p.size(), q.size());
  if (e.pairs == 0) return e;
  double sum = 0;
  for (std::size_t i = 0; i < e.pairs; ++i) {
    const double d = (scene_from_map.apply(p[i]) - q[i]).norm();
    sum += d * d;
    e.max_m = std::max(e.max_m, d);
  }
  e.rmse_m = std::sqrt(sum / static_cast<double>(e.pairs));
  return e;
}

}  // namespace refmap::eval
