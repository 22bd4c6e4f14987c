// The region shadow of a mirror's update (MirrorShadow::kRegion, before issue 15;
// docs/map-update.md "Real walls behind a free-standing mirror"): the region the segment's end
// points cast from every viewpoint, down to a depth, with the heuristics that keep real walls in
// it. Internal to slam/map_update.cpp.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>

#include "slam/map_update.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam::detail {

// A pose the object was seen from, with its signed distance from the object's line.
struct Viewpoint {
  Eigen::Vector2f origin;
  float side;  // signed_distance(origin, a, b), never 0
};

struct EraseCount {
  std::size_t cells = 0, far_cells = 0;  // far: of cells, those beyond `depth`
  float depth = 0.0f;                    // m behind the line
};

// The shadow as the region the segment casts from the viewpoints, down to the deepest behind
// point plus erase_margin_m (max_erase_depth_m without behind points).
EraseCount erase_region_shadow(TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                               std::span<const Viewpoint> views,
                               std::span<const ObjectObservation> observations, float deepest,
                               bool have_rays, const MapUpdateOptions& options);

}  // namespace refmap::slam::detail
