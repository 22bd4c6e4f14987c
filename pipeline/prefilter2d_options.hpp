// Options of the 2D Pre-Filter (thesis section 6.1.2, Algorithm 9). Defaults are the values of
// appendix A.5.1 where the thesis gives one (named in brackets); the others are refmap's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "pipeline/line_extraction.hpp"

namespace refmap::pipeline {

struct PrefilterOptions {
  // Step 1, receiveScanTuple(): echoes outside [range_min_m, range_max_m] are dropped.
  float range_min_m = 0.3f;   // [minMeasureDistance = 300 mm]
  float range_max_m = 60.0f;  // [maxMeasureDistance = 60000 mm]

  // Step 2, removeSparsePoints() (eq. 6.1, made symmetric): an echo is removed unless at least
  // sparse_min_neighbours echoes of the beams within sparse_window_beams on either side are
  // within eps_jump(r, k) = jump_min_m + k * r * |angle increment| * tan(jump_max_incidence_rad)
  // in range (k = beam distance). The second term is the range step between adjacent beams on
  // a plane seen at that incidence, so walls stay and isolated / mixed (jumping-edge) points,
  // which lie between two surfaces, go. sparse_window_beams = 0 turns the step off.
  int sparse_window_beams = 1;
  int sparse_min_neighbours = 1;
  float jump_min_m = 0.05f;
  float jump_max_incidence_rad = 1.3089969f;  // 75 degrees
  // Step 2b (refmap), mixed pixels: an echo between its neighbours' ranges, more than this from
  // each and from both sides' linear extrapolation, is invalid (prefilter2d.cpp). 0 turns it off.
  float mixed_pixel_m = 0.05f;

  // Step 3, identifyReflection() (eq. 6.2, 6.3): the echoes of a beam that lie further than
  // this behind its nearest echo are "affected", that nearest echo (and any echo within this of
  // it) "surface"; beams whose echoes all lie within it are "valid".
  float echo_difference_m = 0.05f;  // [substract_threshold_dist]

  // Step 4, findLine() (Algorithm 9 lines 5-6).
  int min_surface_points = 30;             // eps_n_minSurface [ransac_points2fit]
  int ransac_iterations = 100;             // [ransac_iterations]
  float ransac_threshold_m = 0.04f;        // perpendicular inlier distance [ransac_threshold]
  int min_object_points = 10;              // inliers per object after splitting at gaps
  float object_max_gap_m = 0.3f;           // along-line gap that separates two objects
  int max_objects = 8;                     // [multiline = true]; 1 means multiline = false
  std::uint64_t seed = 0x5EEDF1173E2Dull;  // mixed with LaserScan::sequence per scan

  // Step 5, re-mask inside each object's sector (Algorithm 9 lines 7-22, eq. 6.4).
  float plane_epsilon_m =
      0.05f;  // eps_plane, along the beam [particlefilter_threshold_dist_mirror]
  float sector_margin_rad = 0.043633231f;  // 2.5 deg per side [particlefilter_threshold_angle]

  // The first problem as "field = value: must be in <range>", or nullopt when all are valid.
  std::optional<std::string> validate() const;

  LineExtractionOptions line_extraction() const {
    return {
        {ransac_iterations, ransac_threshold_m}, min_object_points, object_max_gap_m, max_objects};
  }
};

}  // namespace refmap::pipeline
