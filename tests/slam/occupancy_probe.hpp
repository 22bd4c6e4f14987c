// Questions the map tests ask of an exported occupancy grid.
#pragma once

#include <Eigen/Core>

#include "slam/occupancy_export.hpp"

namespace refmap::slam::testing {

// Occupied cells whose centres lie in the world box [lo, hi].
inline int occupied_in_box(const OccupancyGrid& occ, Eigen::Vector2f lo, Eigen::Vector2f hi) {
  int count = 0;
  for (int y = 0; y < occ.height; ++y) {
    for (int x = 0; x < occ.width; ++x) {
      if (occ.at(x, y) != Occupancy::kOccupied) continue;
      const Eigen::Vector2f w = occ.origin + Eigen::Vector2f(x + 0.5f, y + 0.5f) * occ.resolution;
      if ((w.array() >= lo.array()).all() && (w.array() <= hi.array()).all()) ++count;
    }
  }
  return count;
}

}  // namespace refmap::slam::testing
