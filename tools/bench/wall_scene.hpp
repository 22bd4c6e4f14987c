// Synthetic 2D scenes of wall segments for the SLAM benchmarks: every beam of a scan traced to
// the nearest wall, the hits in the scanner's frame; and the percentiles the benchmarks report.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "slam/beam_geometry.hpp"
#include "slam/pose2.hpp"

namespace refmap::bench {

struct Wall {
  Eigen::Vector2d a, b;
};

// Range along the ray from o in direction d (unit) to wall w; infinity when the ray misses it.
inline double ray_to_wall(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Wall& w) {
  const Eigen::Vector2d e = w.b - w.a, ao = w.a - o;
  const double den = d.x() * e.y() - d.y() * e.x();
  if (std::abs(den) < 1e-12) return std::numeric_limits<double>::infinity();
  const double t = (ao.x() * e.y() - ao.y() * e.x()) / den;
  const double s = (ao.x() * d.y() - ao.y() * d.x()) / den;
  return t > 1e-9 && s >= 0.0 && s <= 1.0 ? t : std::numeric_limits<double>::infinity();
}

inline const Wall& wall_of(const Wall& w) { return w; }
inline const Wall& wall_of(const Wall* w) { return *w; }

// The scan seen from `pose`: for each beam the nearest of `walls` (Walls or pointers to them)
// within range, in the scanner's frame; beams that hit nothing in range give no point.
template <typename Walls>
std::vector<Eigen::Vector2f> trace_scan(const Walls& walls, const slam::Pose2& pose,
                                        const slam::BeamGeometry& beams) {
  std::vector<Eigen::Vector2f> pts;
  for (int i = 0; i < beams.count; ++i) {
    const double a = beams.angle(i), wa = pose.yaw + a;
    const Eigen::Vector2d o(pose.x, pose.y), d(std::cos(wa), std::sin(wa));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& w : walls) best = std::min(best, ray_to_wall(o, d, wall_of(w)));
    if (best < beams.max_range) {
      pts.emplace_back(static_cast<float>(best * std::cos(a)),
                       static_cast<float>(best * std::sin(a)));
    }
  }
  return pts;
}

// The q-quantile (0..1) of v, nearest rank below; 0 for no values.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

}  // namespace refmap::bench
