// Beams of a later sweep through a mirror the 3D Post-Filter decided (issue 15): what they show is
// a reflection, so they are not mapped where they ended (the 2D rule, pipeline/known_objects.hpp).
// Without it, every sweep in which the Pre-Filter does not see the mirror (a mirror echoes only
// near perpendicular incidence) maps the room the mirror shows again: a robot standing in front
// of a mirror grows that phantom room with every half turn after the last map update erased it.
// Pure: no threads; the map thread makes one per Post-Filter run, the sweep thread reads it.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <vector>

#include "pipeline/masked_scan.hpp"  // EchoLabel
#include "pipeline/postfilter3d/postfilter3d.hpp"
#include "pipeline/prefilter3d/plane_geometry.hpp"
#include "pipeline/sweep/sweep_assembler.hpp"

namespace refmap::pipeline::postfilter3d {

// The mirrors of one Post-Filter run; immutable once made.
struct KnownMirrors3d {
  std::vector<prefilter3d::PlaneRect> mirrors;  // normal towards the viewpoints
  // An echo farther than this behind a mirror's plane went through it: the map update's rule
  // (the vision cone's depth, classify.vision_cone_threshold_m); nearer is the mirror itself or
  // the wall it hangs on.
  float behind_m = 0.0f;

  // The run's objects decided `mirror`; glass and unknown objects mask nothing (what lies behind
  // glass is real, and an unknown object is no evidence).
  static KnownMirrors3d of(std::span<const Classified3d> objects,
                           const PostFilter3dOptions& options);
  bool empty() const { return mirrors.empty(); }
};

// Labels kAffected every kValid echo of `sweep` whose beam, from its line's optical centre
// (`line_origins[line]`, else Sweep::origin), crosses a known mirror inside its rectangle and
// ends more than behind_m behind it: kept for the Post-Filter's history as a mirrored echo, not
// mapped. `labels` is the Pre-Filter's, one per sweep slot. Returns how many were relabelled.
std::size_t mark_through_known_mirrors(const sweep::Sweep& sweep,
                                       std::span<const Eigen::Vector3d> line_origins,
                                       const KnownMirrors3d& known, std::span<EchoLabel> labels);

}  // namespace refmap::pipeline::postfilter3d
