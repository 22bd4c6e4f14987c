// Map editing for the post-filter's map update (thesis section 6.1.5, the prototype's
// pushForceIn): write a surface, or reset a region, directly into the TSD grid.
//
// Forcing values into a TSD grid can leave two zero crossings (figure 6.12, "double wall"):
// the old field outside the overwritten cells keeps its own crossing. force_surface therefore
// overwrites the whole truncation band on both sides with the field of one thin two-sided
// sheet (positive on both sides, a negative core of `core_cells` behind the front face) and
// clears, just behind the band, the negative remnants of an old surface whose crossing the band
// replaced. Each side of the new surface then shows exactly one crossing. A surface whose back
// lies inside a wall is forced in one-sided instead (ForceSurfaceOptions::back_face).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <vector>

#include "slam/tsd_grid.hpp"

namespace refmap::slam {

struct ForceSurfaceOptions {
  float core_cells = 1.5f;  // thickness of the negative core behind the front face, cells
  float weight = -1.0f;     // weight written; < 0: the grid's max_weight (full confidence)
  // How far from the core cells are written, in front of the front face and behind the back
  // face (cells); <= 0: the whole truncation band, and behind it the old crossing's remnants are
  // cleared. A thin side keeps what was measured beyond it: glass, whose beams measured what
  // stands behind the pane (a sideboard 10 cm behind it), and a surface forced again
  // (pipeline/known_objects.hpp) over the free space beams carved across it since.
  float front_cells = 0.0f;
  float back_cells = 0.0f;
  // false: one-sided, for an opaque surface whose back lies inside something measured (a mirror
  // on a wall: hangs_on_a_wall() in slam/map_update.cpp). Behind the core the field falls on
  // over the whole band, as behind the wall itself; nothing behind the band is cleared. A back
  // face there was free space in the wall, and beside the mirror's ends, where it met the wall's
  // own band, the export drew a stub of surface a band deep into the wall
  // (corridor-facing-mirrors: 4 cells at each of its four mirror ends).
  bool back_face = true;
  // true: the remnants behind the band are only collected (into force_surface's scratch), and
  // clear_unjoined_remnants() clears them once the band is final. A pane's band is rewritten
  // again from the beams through it (restore_behind_glass in slam/map_update.cpp): where that
  // brings back a surface measured in the band, the negative cells behind the band are its
  // inside (glass-room's sideboard, 10 cm behind the north pane and 40 cm deep), no remnant.
  bool remnants_after_band = false;
};

// Surface on segment a -> b (world, m), front face on the side `side_normal` points to (the
// side it was seen from). Cells beyond the ends of the segment are left alone.
void force_surface(TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                   const Eigen::Vector2f& side_normal, const ForceSurfaceOptions& options = {});

// A surface an object's map update forced in, kept to be forced again (pipeline/known_objects.hpp).
struct ForcedSurface {
  Eigen::Vector2f a{0, 0}, b{0, 0}, side_normal{0, 0};
  ForceSurfaceOptions options;
};

// The same; `scratch` holds the cells it clears (reused: no allocation once it is large enough),
// or with `remnants_after_band` those to clear later.
void force_surface(TsdGrid& grid, const ForcedSurface& surface,
                   std::vector<Eigen::Vector2i>& scratch);

// Clears each remnant whose normal line the final band no longer meets negative (its last cell
// towards the remnant known and < 0): there the remnant would draw a second crossing just
// behind the band. Returns how many it cleared.
std::size_t clear_unjoined_remnants(TsdGrid& grid, const ForcedSurface& surface,
                                    std::span<const Eigen::Vector2i> remnants);

enum class ClearTo { kUnknown, kFree };

// Resets every cell whose centre lies inside `polygon` (world, m, either orientation), e.g. the
// space behind a mirror. Call it before force_surface on the polygon's border: it resets
// whatever lies inside, the forced surface included.
void clear_region(TsdGrid& grid, std::span<const Eigen::Vector2f> polygon,
                  ClearTo to = ClearTo::kUnknown);

}  // namespace refmap::slam
