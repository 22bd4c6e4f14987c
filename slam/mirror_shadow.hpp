// A mirror's shadow as the rays that went through it, and the evidence of direct observation
// that its erase must respect (issue 15, "Do no harm"):
// - the shadow is the set of cells crossed by measured beams whose sight line (sensor origin ->
//   reported point) crossed the mirror: from the crossing on, past the reported point by the
//   truncation band (the band the grid wrote behind that phantom surface); nothing drawn from
//   the mirror's end points;
// - a surface seen directly (by beams that crossed no known reflective object) from at least
//   two distinct viewpoints is never erased;
// - free space crossed by such a beam is never turned unknown: a phantom surface written there
//   becomes free again, free cells stay as they are.
// The evidence is gathered by the caller (the Post-Filter's history, world frame); this only
// rasterises it onto the grid. Not for the per-scan path: it allocates a mask over the shadow.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <vector>

#include "slam/sight_line.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

// What beams saw without crossing any known reflective object.
struct DirectEvidence {
  // Surfaces hit directly from at least two distinct viewpoints: the centroid of the hits of
  // one history cell (side surface_cell_m). The surface lies within half that side of it.
  std::vector<Eigen::Vector2f> surfaces;
  float surface_cell_m = 0.05f;
  // The direct beams (their free space is everything in front of the reported point).
  std::vector<SightLine> free;
};

struct ShadowOptions {
  float segment_margin_m = 0.02f;         // the mirror's ends are known within this (m)
  float beam_increment = 0.00436332313f;  // rad: the beam's footprint grows with range by this
};

struct ShadowEraseCount {
  std::size_t shadow_cells = 0;  // known cells the through-mirror rays crossed
  std::size_t erased = 0;        // of those, reset to unknown
  std::size_t freed = 0;  // of those, phantom surfaces in directly seen free space, made free
  std::size_t kept_surface = 0;  // of those, kept: a surface seen directly from >= 2 viewpoints
  std::size_t kept_free = 0;     // of those, kept: free, and seen free directly
  std::size_t through_rays = 0;  // sight lines that crossed the mirror (others are ignored)
};

// Erases the mirror a-b's shadow from `grid` under the rules above. `through` may hold any
// sight lines: only those that went through the segment (sight_line_through(): ending behind
// its line, passing within their beam's width of it, its ends known within the margin) are
// used. `direct` may be null (no protection).
ShadowEraseCount erase_mirror_shadow(TsdGrid& grid, const Eigen::Vector2f& a,
                                     const Eigen::Vector2f& b, std::span<const SightLine> through,
                                     const DirectEvidence* direct,
                                     const ShadowOptions& options = {});

}  // namespace refmap::slam
