#include "pipeline/known_objects.hpp"

#include "slam/reflection.hpp"

namespace refmap::pipeline {
namespace {

bool same_segment(const Eigen::Vector2f& a0, const Eigen::Vector2f& b0, const Eigen::Vector2f& a1,
                  const Eigen::Vector2f& b1, float within) {
  return (a0 - a1).norm() < within && (b0 - b1).norm() < within;
}

}  // namespace

// force_surface clears at most the cells of its bounding box behind the band; a few thousand
// for the objects of a room. Larger objects grow it once, off the steady state.
KnownObjects::KnownObjects() { scratch_.reserve(4096); }

void KnownObjects::remember_mirror(const slam::ReflectiveObject& mirror) {
  for (std::size_t m = 0; m < mirror_count_; ++m) {
    if (same_segment(mirrors_[m].a, mirrors_[m].b, mirror.a, mirror.b, kSameObject)) {
      mirrors_[m] = mirror;
      return;
    }
  }
  if (mirror_count_ < kCapacity) mirrors_[mirror_count_++] = mirror;
}

void KnownObjects::remember_surface(const slam::ForcedSurface& surface) {
  // Forced again, only the core and a cell each side: the band around it was written the first
  // time, and what beams measured there since (through glass) is real.
  slam::ForcedSurface kept = surface;
  kept.options.front_cells = kept.options.back_cells = kSlabCells;
  for (std::size_t s = 0; s < surface_count_; ++s) {
    if (same_segment(surfaces_[s].a, surfaces_[s].b, kept.a, kept.b, kSameObject)) {
      surfaces_[s] = kept;
      return;
    }
  }
  if (surface_count_ < kCapacity) surfaces_[surface_count_++] = kept;
}

void KnownObjects::clear() {
  mirror_count_ = 0;
  surface_count_ = 0;
}

bool KnownObjects::through_mirror(const slam::Pose2& pose, const Eigen::Vector2f& point) const {
  for (std::size_t m = 0; m < mirror_count_; ++m) {
    if (slam::beam_crossing_to(pose, point, mirrors_[m].a, mirrors_[m].b, kMirrorEndMargin)
            .has_value())
      return true;
  }
  return false;
}

std::size_t KnownObjects::reassert(slam::TsdGrid& grid) {
  for (std::size_t s = 0; s < surface_count_; ++s)
    slam::force_surface(grid, surfaces_[s], scratch_);
  return surface_count_;
}

}  // namespace refmap::pipeline
