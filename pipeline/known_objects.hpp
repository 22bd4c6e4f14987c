// The reflective objects the SLAM thread knows from the Post-Filter's map updates (issue 15).
//
// Mirrors: beams through a known mirror show a reflection and are not mapped.
// Surfaces: a live update is computed on a copy of the map and applied later, a slice per scan;
// a cell SLAM wrote meanwhile is left as SLAM has it (slam/map_delta.hpp). Before a mirror is
// known, and through glass always, SLAM's beams carve free space across the object's line, so
// the forced surface (thesis section 6.1.5) is what such conflicts take first: a mirror missing
// from the map, a pane worn through. The surfaces are therefore forced again when an update has
// been applied, after a whole update and when the stage ends, as the lossless update (applied
// after the last scan) forces them last; again only the core and a cell on each side of it.
// SLAM thread only. Fixed capacity: nothing is allocated per scan.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "slam/map_update.hpp"
#include "slam/pose2.hpp"
#include "slam/tsd_edit.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::pipeline {

class KnownObjects {
 public:
  static constexpr std::size_t kCapacity = 32;  // of each; more are ignored
  // A beam ending this close beyond a known mirror's ends still counts as through it (m): the
  // pose is the scan's, its end beams are taken up to 12 ms later.
  static constexpr float kMirrorEndMargin = 0.05f;

  KnownObjects();

  // The same object refitted (both ends within kSameObject of a known one) replaces it.
  void remember_mirror(const slam::ReflectiveObject& mirror);
  void remember_surface(const slam::ForcedSurface& surface);
  void clear();  // a map reset: the objects belong to the old map

  // Whether the beam from `pose` to `point` (world) crosses a known mirror.
  bool through_mirror(const slam::Pose2& pose, const Eigen::Vector2f& point) const;

  // Forces every known surface into `grid` again; returns how many.
  std::size_t reassert(slam::TsdGrid& grid);

  std::size_t mirrors() const { return mirror_count_; }
  std::size_t surfaces() const { return surface_count_; }

 private:
  static constexpr float kSameObject = 0.3f;  // m
  // ForceSurfaceOptions::front_cells and back_cells of a surface forced again.
  static constexpr float kSlabCells = 1.0f;

  std::array<slam::ReflectiveObject, kCapacity> mirrors_{};
  std::size_t mirror_count_ = 0;
  std::array<slam::ForcedSurface, kCapacity> surfaces_{};
  std::size_t surface_count_ = 0;
  std::vector<Eigen::Vector2i> scratch_;  // force_surface's, reserved once
};

}  // namespace refmap::pipeline
