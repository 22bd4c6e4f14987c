#include "pipeline/prefilter3d/prefilter3d_options.hpp"

#include <sstream>

#include "pipeline/options_check.hpp"

namespace refmap::pipeline::prefilter3d {

namespace {

template <typename T>
std::optional<std::string> check(const char* field, T value, T lo, T hi, bool open_low = false) {
  return check_range("prefilter3d", field, value, lo, hi, open_low);
}

std::optional<std::string> check_less(const char* field, float value, const char* other,
                                      float limit) {
  if (value < limit) return std::nullopt;
  std::ostringstream message;
  message << "prefilter3d." << field << " = " << value << ": must be less than prefilter3d."
          << other << " (" << limit << ')';
  return message.str();
}

}  // namespace

std::optional<std::string> PreFilter3dOptions::validate() const {
  constexpr float kPi = 3.14159265f;
  for (auto problem : {
           check("range_min_m", range_min_m, 0.0f, 100.0f),
           check("range_max_m", range_max_m, 0.0f, 100.0f, true),
           check_less("range_min_m", range_min_m, "range_max_m", range_max_m),
           check("box_min_x_m", box_min_x_m, -10.0f, 10.0f),
           check("box_min_y_m", box_min_y_m, -10.0f, 10.0f),
           check("box_min_z_m", box_min_z_m, -10.0f, 10.0f),
           check("box_max_x_m", box_max_x_m, -10.0f, 10.0f),
           check("box_max_y_m", box_max_y_m, -10.0f, 10.0f),
           check("box_max_z_m", box_max_z_m, -10.0f, 10.0f),
           check_less("box_min_x_m", box_min_x_m, "box_max_x_m", box_max_x_m),
           check_less("box_min_y_m", box_min_y_m, "box_max_y_m", box_max_y_m),
           check_less("box_min_z_m", box_min_z_m, "box_max_z_m", box_max_z_m),
           check("outlier_min_neighbours", outlier_min_neighbours, 0, 10000),
           check("outlier_radius_m", outlier_radius_m, 0.0f, 5.0f, true),
           check("outlier_expected_share", outlier_expected_share, 0.0f, 1.0f, true),
           check("outlier_floor_neighbours", outlier_floor_neighbours, 0, 10000),
           check("outlier_radius_beam_steps", outlier_radius_beam_steps, 0.0f, 100.0f),
           check("beam_step_rad", beam_step_rad, 0.0f, 0.1f, true),
           check("echo_difference_m", echo_difference_m, 0.0f, 10.0f, true),
           check("cluster_tolerance_m", cluster_tolerance_m, 0.0f, 5.0f, true),
           check("plane_min_points", plane_min_points, 3, 10000000),
           check("plane_threshold_m", plane_threshold_m, 0.0f, 1.0f, true),
           check("plane_max_iterations", plane_max_iterations, 1, 100000),
           check("max_planes_per_cluster", max_planes_per_cluster, 1, 64),
           check("max_objects", max_objects, 1, 1024),
           check("merge_angle_rad", merge_angle_rad, 0.0f, 0.5f * kPi),
           check("merge_gap_m", merge_gap_m, 0.0f, 10.0f),
           check("vision_cone_threshold_m", vision_cone_threshold_m, 0.0f, 1.0f, true),
           check("min_vote_points", min_vote_points, 1, 1000000),
           check("intensity_factor_threshold", intensity_factor_threshold, 0.0f, 1000.0f, true),
           check("intensity_range_exponent", intensity_range_exponent, 0.0f, 4.0f),
           check("icp_max_translation_m", icp_max_translation_m, 0.0f, 10.0f),
           check("icp_max_rotation_rad", icp_max_rotation_rad, 0.0f, kPi),
           check("icp_max_fitness", icp_max_fitness, 0.0f, 100.0f, true),
           check("icp_min_points", icp_min_points, 3, 1000000),
           check("icp_max_correspondence_m", icp_max_correspondence_m, 0.0f, 5.0f, true),
           check("icp_max_iterations", icp_max_iterations, 1, 10000),
           check("icp_inlier_m", icp_inlier_m, 0.0f, icp_max_correspondence_m, true),
           check("icp_min_matched_share", icp_min_matched_share, 0.0f, 1.0f),
           check("icp_max_source_points", icp_max_source_points, 3, 10000000),
           check("icp_max_target_points", icp_max_target_points, 3, 10000000),
           check("icp_min_observed_share", icp_min_observed_share, 0.0f, 1.0f),
           check("variation_band", variation_band, 0.0f, 10.0f, true),
           check("variation_threshold", variation_threshold, 0.0f, 1.0f),
           check("blind_factor_ratio", blind_factor_ratio, 0.0f, 100.0f),
       }) {
    if (problem) return problem;
  }
  return std::nullopt;
}

}  // namespace refmap::pipeline::prefilter3d
