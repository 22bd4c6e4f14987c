#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>

#include "pipeline/options_check.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"

namespace refmap::pipeline {

namespace {

template <typename T>
std::optional<std::string> check(const char* field, T value, T lo, T hi, bool open_low = false) {
  return check_range("pipeline3d", field, value, lo, hi, open_low);
}

}  // namespace

std::string Pipeline3dOptions::validate() const {
  if (auto problem = sweep.validate(); !problem.empty()) return problem;
  if (auto problem = rig.validate(); !problem.empty()) return problem;
  if (auto problem = prefilter.validate()) return *problem;
  if (auto problem = map.validate(); !problem.empty()) return problem;
  if (auto problem = postfilter_options.validate()) return *problem;
  if (auto problem = loop_closure.validate(); !problem.empty()) return "pipeline3d.loop_closure: " + problem;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  for (auto problem : {
           check("constant_rpm", constant_rpm, -120.0, 120.0),
           check("constant_start_angle_rad", constant_start_angle_rad, -kTwoPi, kTwoPi),
           check("horizontal_window_deg", horizontal_window_deg, 0.1, 45.0),
           check("pose_wait_ms", pose_wait_ms, 1, 60000),
           check<std::size_t>("queue_capacity", queue_capacity, 4, 4096),
           check<std::size_t>("live_scan_backlog", live_scan_backlog, 1, queue_capacity - 1),
           check<std::size_t>("sweep_queue_capacity", sweep_queue_capacity, 1, 16),
           check("snapshot_every_sweeps", snapshot_every_sweeps, 0, 1000),
       }) {
    if (problem) return *problem;
  }
  if (angle_source == RigAngleSource::ConstantRate && constant_rpm == 0.0) {
    return "pipeline3d.constant_rpm = 0: must not be 0 with angle_source constant_rate (the rig must turn)";
  }
  if (!std::isfinite(fixed_pose.x) || !std::isfinite(fixed_pose.y) || !std::isfinite(fixed_pose.yaw)) {
    return "pipeline3d.fixed_pose: must be finite";
  }
  return {};
}

}  // namespace refmap::pipeline
