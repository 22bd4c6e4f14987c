#include "tools/eval/carmen_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>

namespace refmap::eval {

slam::TsdSlam2dOptions carmen_slam_options() {
  slam::TsdSlam2dOptions o;
  o.registration.coarse = slam::CoarseSearchMode::kAlways;
  o.model_angle_margin = 0.7f;
  o.model_oversampling = 2;
  o.motion_damping = 0.5f;  // best of 0.25 / 0.5 / 1.0 on the Intel log
  return o;
}

float carmen_no_return_range(const CarmenLog& log) {
  float largest = 0.0f;
  for (const auto& scan : log.scans) {
    for (const float r : scan.ranges) {
      if (std::isfinite(r)) largest = std::max(largest, r);
    }
  }
  if (!(largest > 0.0f)) return kCarmenNoReturnRange;
  return std::min(kCarmenNoReturnRange, largest * (1.0f - kCarmenSaturationBand));
}

ErrorStats error_stats(std::vector<double> values) {
  ErrorStats s;
  if (values.empty()) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  s.max = *std::max_element(values.begin(), values.end());
  std::sort(values.begin(), values.end());
  const std::size_t m = values.size() / 2;
  s.median = values.size() % 2 == 1 ? values[m] : 0.5 * (values[m - 1] + values[m]);
  return s;
}

CarmenEvalReport evaluate_carmen(const CarmenLog& log, const slam::TsdSlam2dOptions& options,
                                 float no_return_range,
                                 const std::function<void(std::size_t)>& after_scan) {
  CarmenEvalReport report;
  if (log.scans.empty()) return report;
  const int beams = static_cast<int>(log.scans.front().ranges.size());
  slam::BeamGeometry geometry =
      flaser_geometry(beams, log.front_fov_rad.value_or(kCarmenDefaultFov));
  geometry.max_range = std::min(options.max_range, no_return_range);
  slam::TsdSlam2d slam(options, geometry);
  const std::size_t tile_bytes = sizeof(slam::TsdCell) *
                                 static_cast<std::size_t>(slam.map().tile_side()) *
                                 static_cast<std::size_t>(slam.map().tile_side());
  std::vector<Eigen::Vector2f> points;
  std::vector<double> trans, rot;
  std::int64_t total_us = 0;
  for (const auto& scan : log.scans) {
    points.clear();
    for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
      const float r = scan.ranges[i];
      if (!(r > 0.0f) || r >= no_return_range) continue;
      const float a = geometry.angle(static_cast<int>(i));
      points.emplace_back(r * std::cos(a), r * std::sin(a));  // laser frame
    }
    const auto t0 = std::chrono::steady_clock::now();
    const slam::ScanResult r = slam.process(points, scan.ipc_timestamp);
    total_us +=
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0)
            .count();
    report.trajectory.push_back(r.pose);
    report.per_scan.push_back({r.accepted,
                               r.coarse_used,
                               r.wide_search,
                               r.relocalised,
                               r.inlier_fraction,
                               0.0,
                               0.0,
                               {},
                               {}});
    report.peak_map_bytes =
        std::max(report.peak_map_bytes, slam.map().allocated_tiles() * tile_bytes);
    if (after_scan) after_scan(report.trajectory.size());
  }
  for (std::size_t i = 1; i < log.scans.size(); ++i) {
    const slam::Pose2 est = slam::between(report.trajectory[i - 1], report.trajectory[i]);
    const slam::Pose2 ref = slam::between(log.scans[i - 1].pose, log.scans[i].pose);
    trans.push_back(std::hypot(est.x - ref.x, est.y - ref.y));
    rot.push_back(std::abs(slam::wrap_angle(est.yaw - ref.yaw)) * 180.0 / std::numbers::pi);
    report.per_scan[i].trans_err_m = trans.back();
    report.per_scan[i].rot_err_deg = rot.back();
    report.per_scan[i].motion = est;
    report.per_scan[i].reference_motion = ref;
  }
  report.scans = slam.scans();
  report.rejected = slam.rejected();
  report.wide_searches = slam.wide_searches();
  report.relocalisations = slam.relocalisations();
  const slam::TsdGrid& map = slam.map();
  if (const slam::CellBox box = map.known_bounds(); !box.empty()) {
    const double c = map.cell_size(), ox = map.origin().x(), oy = map.origin().y();
    report.map_extent_m = {ox + box.min_x * c, oy + box.min_y * c, ox + (box.max_x + 1) * c,
                           oy + (box.max_y + 1) * c};
  }
  report.trans_m = error_stats(std::move(trans));
  report.rot_deg = error_stats(std::move(rot));
  report.mean_scan_us = static_cast<double>(total_us) / static_cast<double>(report.scans);
  return report;
}

}  // namespace refmap::eval
