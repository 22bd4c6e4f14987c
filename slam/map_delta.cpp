#include "slam/map_delta.hpp"

#include <algorithm>

namespace refmap::slam {
namespace {

bool same(const TsdCell& a, const TsdCell& b) {
  // Unknown cells compare equal whatever their tsd (TsdCell{} and a reset cell alike).
  if (a.weight <= 0.0f && b.weight <= 0.0f) return true;
  return a.tsd == b.tsd && a.weight == b.weight;
}

TsdCell value_at(const TsdGrid& grid, int ix, int iy) {
  const TsdCell* c = grid.cell(ix, iy);
  return c ? *c : TsdCell{};
}

}  // namespace

std::vector<CellChange> diff(const TsdGrid& before, const TsdGrid& after) {
  std::vector<CellChange> changes;
  const CellBox box = after.allocated_bounds();
  if (box.empty()) return changes;
  const int ts = after.tile_side();
  // Edits only reset or write cells: every cell they touched lies in a partition of `after`.
  for (int ty = after.tile_of(box.min_y); ty <= after.tile_of(box.max_y); ++ty) {
    for (int tx = after.tile_of(box.min_x); tx <= after.tile_of(box.max_x); ++tx) {
      const TsdCell* tile = after.tile(tx, ty);
      if (tile == nullptr) continue;
      const TsdCell* old_tile = before.tile(tx, ty);
      for (int ly = 0; ly < ts; ++ly) {
        for (int lx = 0; lx < ts; ++lx) {
          const TsdCell& now = tile[ly * ts + lx];
          const TsdCell was = old_tile ? old_tile[ly * ts + lx] : TsdCell{};
          if (same(was, now)) continue;
          changes.push_back({tx * ts + lx, ty * ts + ly, was, now});
        }
      }
    }
  }
  return changes;
}

SliceResult apply_slice(TsdGrid& grid, const std::vector<CellChange>& changes, std::size_t first,
                        std::size_t budget) {
  SliceResult r;
  const std::size_t end = std::min(changes.size(), first + std::min(budget, changes.size()));
  for (std::size_t k = first; k < end; ++k) {
    const CellChange& c = changes[k];
    if (!same(value_at(grid, c.ix, c.iy), c.before)) {
      ++r.conflicts;
      if (c.after.weight <= 0.0f) ++r.erase_conflicts;
      continue;
    }
    if (c.after.weight <= 0.0f && grid.cell(c.ix, c.iy) == nullptr) {  // unknown already
      ++r.applied;
      continue;
    }
    if (TsdCell* cell = grid.mutable_cell(c.ix, c.iy)) {
      *cell = c.after;
      ++r.applied;
    }
  }
  r.next = std::max(end, first);
  return r;
}

}  // namespace refmap::slam
