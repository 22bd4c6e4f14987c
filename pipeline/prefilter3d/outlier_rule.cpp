#include "pipeline/prefilter3d/outlier_rule.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace refmap::pipeline::prefilter3d {

int lattice_neighbours(float radius, float a, float b) {
  if (!(radius > 0.0f) || !(a > 0.0f) || !(b > 0.0f)) return 0;
  const double r = radius, r2 = r * r;
  const double rows = std::floor(r / b);
  // A dense lattice (the rig axis): the area estimate, the exact sum would take thousands of rows.
  if (rows > 64.0) return static_cast<int>(std::min(1e9, std::numbers::pi * r2 / (double{a} * b)));
  double count = 0.0;
  for (int j = -static_cast<int>(rows); j <= static_cast<int>(rows); ++j) {
    const double y = j * double{b};
    count += 2.0 * std::floor(std::sqrt(std::max(0.0, r2 - y * y)) / a) + 1.0;
  }
  return static_cast<int>(std::min(1e9, count - 1.0));
}

OutlierNeed OutlierRule::need(float range, float axis_distance) const {
  if (min_neighbours <= 0) return {radius_m, 0};
  if (!range_aware) return {radius_m, min_neighbours};
  // Spacings on a surface facing the beam; at least a micrometre, so that the rig axis itself
  // (rho = 0) reads as the densest lattice rather than a division by zero.
  const float a = std::max(range * beam_step_rad, 1e-6f);
  const float b = std::max(axis_distance * line_step_rad, 1e-6f);
  const float radius = std::max(radius_m, radius_beam_steps * a);
  // Most echoes are in a dense lattice: the cells around the lattice points within R cover the
  // disc of radius R - (half the cell diagonal), so at least that area over a b of them are
  // within R. When a share of that bound already reaches the cap, so would the exact count.
  const double inner = std::max(0.0, double{radius} - 0.5 * std::hypot(double{a}, double{b}));
  const double at_least = std::numbers::pi * inner * inner / (double{a} * b) - 1.0;
  if (expected_share * at_least >= min_neighbours) return {radius, min_neighbours};
  const int expected = lattice_neighbours(radius, a, b);
  const int share = static_cast<int>(std::floor(expected_share * static_cast<float>(expected)));
  return {radius, std::min(min_neighbours, std::max(floor_neighbours, share))};
}

}  // namespace refmap::pipeline::prefilter3d
