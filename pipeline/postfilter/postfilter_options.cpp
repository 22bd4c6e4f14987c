#include "pipeline/postfilter/postfilter_options.hpp"

#include "pipeline/options_check.hpp"

namespace refmap::pipeline::postfilter {

namespace {

template <typename T>
std::optional<std::string> check(const char* field, T value, T lo, T hi, bool open_low = false) {
  return check_range("postfilter2d", field, value, lo, hi, open_low);
}

}  // namespace

std::optional<std::string> PostFilterOptions::validate() const {
  constexpr float kPi = 3.14159265f;
  for (auto problem : {
           check("keep_margin_m", keep_margin_m, 0.0f, 10.0f),
           check("valid_cell_m", valid_cell_m, 0.0f, 1.0f, true),
           check("ransac_threshold_m", ransac_threshold_m, 0.0f, 1.0f, true),
           check("ransac_iterations", ransac_iterations, 1, 100000),
           check("ransac_max_points", ransac_max_points, 2, 10000000),
           check("min_object_points", min_object_points, 2, 1000000),
           check("min_supporting_scans", min_supporting_scans, 1, 1000000),
           check("min_length_m", min_length_m, 0.0f, 100.0f),
           check("corner_gap_m", corner_gap_m, 0.0f, 10.0f, true),
           check("merge_angle_rad", merge_angle_rad, 0.0f, 0.5f * kPi),
           check("max_objects", max_objects, 1, 4096),
           check("plane_epsilon_m", plane_epsilon_m, 0.0f, 1.0f, true),
           check("sector_margin_rad", sector_margin_rad, 0.0f, kPi / 6.0f),
           check("min_vote_points", min_vote_points, 1, 1000000),
           check("intensity_factor_threshold", intensity_factor_threshold, 0.0f, 1000.0f, true),
           check("intensity_range_exponent", intensity_range_exponent, 0.0f, 4.0f),
           check("icp_min_points", icp_min_points, 3, 1000000),
           check("icp_max_translation_m", icp_max_translation_m, 0.0f, 10.0f),
           check("icp_max_rotation_rad", icp_max_rotation_rad, 0.0f, kPi),
           check("icp_max_correspondence_m", icp_max_correspondence_m, 0.0f, 5.0f, true),
           check("icp_inlier_m", icp_inlier_m, 0.0f, icp_max_correspondence_m, true),
           check("icp_min_fitness", icp_min_fitness, 0.0f, 1.0f),
           check("icp_max_iterations", icp_max_iterations, 1, 10000),
           check("icp_max_source_points", icp_max_source_points, 3, 10000000),
           check("variation_band", variation_band, 0.0f, 10.0f, true),
           check("variation_threshold", variation_threshold, 0.0f, 1.0f),
           check("mirror_edge_rank", mirror_edge_rank, 1, 1000),
       }) {
    if (problem) return problem;
  }
  return std::nullopt;
}

}  // namespace refmap::pipeline::postfilter
