// A map update as a list of cell changes (issue 15: live map updates that never stall SLAM).
//
// The Post-Filter computes a map update (slam/map_update.hpp) on its own copy of the SLAM map;
// diff() turns the copy before and after into the cells that changed, each with the value it
// was computed against. The SLAM thread then applies the changes a slice at a time between
// scans (apply_slice), writing a cell only when it still holds the value the update was
// computed against: a cell SLAM has written since is a conflict, left as SLAM has it and
// counted, so an update is never applied blindly over newer measurements.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "slam/tsd_grid.hpp"

namespace refmap::slam {

struct CellChange {
  int ix = 0, iy = 0;
  TsdCell before, after;  // before: what the update was computed against (weight 0: unknown)
};

// The cells in which `after` differs from `before` (the same map some edits later), in tile
// order. Unallocated partitions count as unknown. Both grids must share their geometry.
std::vector<CellChange> diff(const TsdGrid& before, const TsdGrid& after);

struct SliceResult {
  std::size_t applied = 0;    // cells written
  std::size_t conflicts = 0;  // cells SLAM changed since `before`: left alone
  // Of those, cells the update would have reset (a phantom SLAM may have mapped again since):
  // the update should be recomputed. Elsewhere SLAM's newer measurement stands.
  std::size_t erase_conflicts = 0;
  std::size_t next = 0;  // index of the first change not yet visited
};

// Visits changes[first, first + budget) (clamped): writes `after` where the grid still holds
// `before` exactly. No allocation except a partition an integrated point reaches for the first
// time (as a scan's push would).
SliceResult apply_slice(TsdGrid& grid, const std::vector<CellChange>& changes, std::size_t first,
                        std::size_t budget);

}  // namespace refmap::slam
