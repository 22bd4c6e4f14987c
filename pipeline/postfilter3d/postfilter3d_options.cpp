#include <string_view>

#include "pipeline/options_check.hpp"
#include "pipeline/postfilter3d/postfilter3d.hpp"

namespace refmap::pipeline::postfilter3d {

namespace {

template <typename T>
std::optional<std::string> check(const char* field, T value, T lo, T hi, bool open_low = false) {
  return check_range("postfilter3d", field, value, lo, hi, open_low);
}

}  // namespace

std::optional<std::string> PostFilter3dOptions::validate() const {
  // The classification options are the Pre-Filter's struct under this group's keys.
  if (auto problem = classify.validate()) {
    constexpr std::string_view kFrom = "prefilter3d.";
    std::string message = *problem;
    for (std::size_t at = message.find(kFrom); at != std::string::npos; at = message.find(kFrom, at)) {
      message.replace(at, kFrom.size(), "postfilter3d.");
    }
    return message;
  }
  constexpr float kPi = 3.14159265f;
  for (auto problem : {
           check("max_sweeps", max_sweeps, 1, 100000),
           check("valid_cell_m", valid_cell_m, 0.0f, 1.0f, true),
           check<std::size_t>("max_valid_cells", max_valid_cells, 1, 1'000'000'000),
           check("max_object_points_per_sweep", max_object_points_per_sweep, 1, 10'000'000),
           check("merge_angle_rad", merge_angle_rad, 0.0f, kPi / 2.0f),
           check("merge_offset_m", merge_offset_m, 0.0f, 1.0f),
           check("merge_gap_m", merge_gap_m, 0.0f, 5.0f),
           check("max_objects", max_objects, 1, 1000),
           check("refit_inlier_m", refit_inlier_m, 0.0f, 1.0f),
           check("keep_margin_m", keep_margin_m, 0.0f, 5.0f),
           check("extent_min_depth_m", extent_min_depth_m, 0.0f, 5.0f),
           check("clear_depth_m", clear_depth_m, 0.0f, 100.0f, true),
           check("reflect_pair_m", reflect_pair_m, 0.0f, 1.0f, true),
           check("reflect_min_pairs", reflect_min_pairs, 3, 1'000'000),
           check("reflect_max_angle_rad", reflect_max_angle_rad, 0.0f, 0.35f),
           check("reflect_max_offset_m", reflect_max_offset_m, 0.0f, 0.5f),
           check("self_radius_m", self_radius_m, 0.0f, 2.0f),
       }) {
    if (problem) return problem;
  }
  return std::nullopt;
}

}  // namespace refmap::pipeline::postfilter3d
