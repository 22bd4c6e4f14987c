// Tiny synthetic world for the slam tests: segments, ray-traced into scans of a BeamGeometry.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "slam/beam_geometry.hpp"
#include "slam/pose2.hpp"

namespace refmap::slam::testing {

struct Wall {
  Eigen::Vector2d a, b;
};

// A 10 m x 7 m room (x in [-4, 6], y in [-3, 4]) with a pillar and a short wall, so that every
// pose constrains all three degrees of freedom.
inline std::vector<Wall> room() {
  return {{{-4, -3}, {6, -3}},    {{6, -3}, {6, 4}},  {{6, 4}, {-4, 4}},
          {{-4, 4}, {-4, -3}},    {{1, 1}, {1.6, 1}}, {{1.6, 1}, {1.6, 1.5}},
          {{1.6, 1.5}, {1, 1.5}}, {{1, 1.5}, {1, 1}}, {{-2, -3}, {-2, -1.5}},
          {{3, 4}, {4, 2.8}}};
}

inline double trace(const std::vector<Wall>& walls, const Eigen::Vector2d& o,
                    const Eigen::Vector2d& d) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& w : walls) {
    const Eigen::Vector2d e = w.b - w.a;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-12) continue;
    const Eigen::Vector2d ao = w.a - o;
    const double t = (ao.x() * e.y() - ao.y() * e.x()) / den;
    const double s = (ao.x() * d.y() - ao.y() * d.x()) / den;
    if (t > 1e-9 && s >= 0.0 && s <= 1.0 && t < best) best = t;
  }
  return best;
}

// End points in the sensor frame of the beams that hit something within max_range.
inline std::vector<Eigen::Vector2f> scan(const std::vector<Wall>& walls, const Pose2& pose,
                                         const BeamGeometry& beams) {
  std::vector<Eigen::Vector2f> pts;
  for (int i = 0; i < beams.count; ++i) {
    const double a = beams.angle(i);
    const double wa = pose.yaw + a;
    const double r = trace(walls, {pose.x, pose.y}, {std::cos(wa), std::sin(wa)});
    if (r < beams.max_range) {
      pts.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)));
    }
  }
  return pts;
}

}  // namespace refmap::slam::testing
