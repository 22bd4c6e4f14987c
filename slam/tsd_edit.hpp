// Map editing for the post-filter's map update (thesis section 6.1.5, the prototype's
// pushForceIn): write a surface, or reset a region, directly into the TSD grid.
//
// Forcing values into a TSD grid can leave two zero crossings (figure 6.12, "double wall"):
// the old field outside the overwritten cells keeps its own crossing. force_surface therefore
// overwrites the whole truncation band on both sides with the field of one thin two-sided
// sheet (positive on both sides, a negative core of `core_cells` behind the front face) and
// clears, just behind the band, the negative remnants of an old surface whose crossing the band
// replaced. Each side of the new surface then shows exactly one crossing.
#pragma once

#include <Eigen/Core>
#include <span>

#include "slam/tsd_grid.hpp"

namespace refmap::slam {

struct ForceSurfaceOptions {
  float core_cells = 1.5f;  // thickness of the negative core behind the front face, cells
  float weight = -1.0f;     // weight written; < 0: the grid's max_weight (full confidence)
};

// Surface on segment a -> b (world, m), front face on the side `side_normal` points to (the
// side it was seen from). Cells beyond the ends of the segment are left alone.
void force_surface(TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                   const Eigen::Vector2f& side_normal, const ForceSurfaceOptions& options = {});

enum class ClearTo { kUnknown, kFree };

// Resets every cell whose centre lies inside `polygon` (world, m, either orientation), e.g. the
// space behind a mirror. Call it before force_surface on the polygon's border: it resets
// whatever lies inside, the forced surface included.
void clear_region(TsdGrid& grid, std::span<const Eigen::Vector2f> polygon,
                  ClearTo to = ClearTo::kUnknown);

}  // namespace refmap::slam
