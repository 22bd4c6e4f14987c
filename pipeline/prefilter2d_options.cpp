#include "pipeline/prefilter2d_options.hpp"

#include "pipeline/options_check.hpp"

#include "pipeline/masked_scan.hpp"

namespace refmap::pipeline {

namespace {

template <typename T>
std::optional<std::string> check(const char* field, T value, T lo, T hi, bool open_low = false) {
  return check_range("prefilter2d", field, value, lo, hi, open_low);
}

}  // namespace

std::optional<std::string> PrefilterOptions::validate() const {
  constexpr float kMaxIncidenceRad = 1.5533430f;  // 89 degrees
  constexpr float kMaxMarginRad = 0.5235988f;     // 30 degrees
  for (auto problem : {
           check("range_min_m", range_min_m, 0.0f, 60.0f),
           check("range_max_m", range_max_m, range_min_m, 100.0f, true),
           check("sparse_window_beams", sparse_window_beams, 0, 8),
           check("sparse_min_neighbours", sparse_min_neighbours, 1,
                 std::max(1, 2 * sparse_window_beams)),
           check("jump_min_m", jump_min_m, 0.0f, 10.0f, true),
           check("mixed_pixel_m", mixed_pixel_m, 0.0f, 1.0f),
           check("jump_max_incidence_rad", jump_max_incidence_rad, 0.0f, kMaxIncidenceRad),
           check("echo_difference_m", echo_difference_m, 0.0f, 10.0f, true),
           check("min_surface_points", min_surface_points, 2, kMaxScanPoints),
           check("ransac_iterations", ransac_iterations, 1, 100000),
           check("ransac_threshold_m", ransac_threshold_m, 0.0f, 1.0f, true),
           check("min_object_points", min_object_points, 2, kMaxScanPoints),
           check("object_max_gap_m", object_max_gap_m, 0.0f, 100.0f, true),
           check("max_objects", max_objects, 1, kMaxLineObjects),
           check("plane_epsilon_m", plane_epsilon_m, 0.0f, 1.0f, true),
           check("sector_margin_rad", sector_margin_rad, 0.0f, kMaxMarginRad),
       }) {
    if (problem) return problem;
  }
  return std::nullopt;
}

}  // namespace refmap::pipeline
