// The plane a mirror's echoes are folded back across, fitted to what the sweeps saw directly
// (docs/postfilter3d.md, "Map update"). Internal to refmap_postfilter3d (the map update and its
// tests); no PCL in this header.
//
// Why: the mirror's plane comes from its own surface echoes, which a mirror returns only near
// perpendicular incidence (a patch of a few cm); a 1 deg error of that normal moves a point
// folded back from 6 m down the path by 2 x 6 m x 0.017 = 20 cm, and a 1 cm offset by 2 cm. The
// folded echoes themselves pin the plane down: reflected across the right plane they lie on the
// surfaces the sweeps saw directly. A plane has three degrees of freedom and each moves the
// reflected points across a wall they land on differently (the offset evenly, the two tilts in
// proportion to the distance from the mirror's centre along its axes), so even one flat wall
// seen both ways fixes all three; a rigid ICP (six) would leave three free there.
#pragma once

#include <Eigen/Core>
#include <span>

#include "pipeline/prefilter3d/plane_geometry.hpp"

namespace refmap::pipeline::postfilter3d {

struct ReflectionFitOptions {
  float pair_m = 0.15f;         // a reflected echo pairs with the nearest valid point within this
  float robust_m = 0.02f;       // residuals beyond this are down-weighted (Huber)
  int min_pairs = 50;           // fewer: the plane is kept as it is
  float max_angle_rad = 0.0524f;  // the fit may turn the normal this far at most (3 deg) ...
  float max_offset_m = 0.05f;     // ... and move the plane this far along it
  float normal_radius_m = 0.15f;  // a valid point's surface normal from its neighbours within this
  int iterations = 20;
  int max_points = 5000;  // reflected echoes used (even subsample beyond)
};

struct ReflectionFit {
  prefilter3d::PlaneRect rect;  // the refined plane (the input's extent), or the input
  bool refined = false;         // false: too few pairs, out of bounds, or no better
  int pairs = 0;                // at the end
  float rms_before_m = 0.0f;    // point-to-surface distance of the paired echoes, initial plane
  float rms_after_m = 0.0f;     // the same pairs' count may differ (pairs are re-found)
  float angle_rad = 0.0f;       // between the input's normal and the refined one
  float offset_m = 0.0f;        // the refined plane's shift at the input's centre
};

// `behind`: echoes behind the mirror (world frame, as measured: down the folded path);
// `valid`: what the sweeps saw directly (the history's valid grid). Deterministic.
ReflectionFit fit_reflection_plane(const prefilter3d::PlaneRect& rect, std::span<const Eigen::Vector3f> behind,
                                   std::span<const Eigen::Vector3f> valid, const ReflectionFitOptions& options = {});

}  // namespace refmap::pipeline::postfilter3d
