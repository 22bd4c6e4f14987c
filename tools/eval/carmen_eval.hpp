// Runs the 2D TSD-SLAM over a CARMEN log's laser scans (laser only, no odometry) and compares
// every relative motion between consecutive scans with the log's reference poses.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "slam/pose2.hpp"
#include "slam/tsd_slam2d.hpp"
#include "tools/eval/carmen.hpp"

namespace refmap::eval {

struct ErrorStats {
  double mean = 0.0, median = 0.0, max = 0.0;
};

// One scan's outcome and the error of the relative motion that ends at it (0 for the first).
struct CarmenScanRecord {
  bool accepted = true;
  bool coarse_used = false;
  bool wide_search = false;  // the local registration failed or was ambiguous
  bool relocalised = false;  // the pose came from the wide search
  float inlier_fraction = 0.0f;
  double trans_err_m = 0.0;
  double rot_err_deg = 0.0;
  // The motion ending at this scan, in the previous scan's frame: estimated and reference.
  slam::Pose2 motion;
  slam::Pose2 reference_motion;
};

struct CarmenEvalReport {
  std::int64_t scans = 0;
  std::int64_t rejected = 0;
  std::int64_t wide_searches = 0;
  std::int64_t relocalisations = 0;
  std::array<double, 4> map_extent_m{};  // x_min, y_min, x_max, y_max of the known cells
  std::size_t peak_map_bytes = 0;        // allocated tiles x tile bytes, the most over the run
  ErrorStats trans_m;                    // |t_est - t_ref| of the relative motions, m
  ErrorStats rot_deg;                    // |yaw_est - yaw_ref| of the relative motions, deg
  std::vector<slam::Pose2> trajectory;   // SLAM poses, world <- laser (world = first scan)
  std::vector<CarmenScanRecord> per_scan;
  double mean_scan_us = 0.0;
};

// Options used for CARMEN logs: the SLAM defaults (thesis limits included, applied to the ICP
// refinement from its start) plus the branch-and-bound coarse search (+-1.5 m, +-45 deg, 5 cm /
// 0.5 deg lattice) on every scan, a model raycast 40 deg wider than the 180 deg scan at
// 0.5 deg, and a half-damped constant-velocity prediction (the logs keep one scan per ~0.5 m /
// 18 deg). Cell size: the 2.5 cm default (5 cm lost the Intel log). The damping is sensitive on
// the Intel log: 0.5 passes, 0.4 and 0.6 do not.
slam::TsdSlam2dOptions carmen_slam_options();

// CARMEN's FLASER ranges at or beyond this (m) are "no return".
inline constexpr float kCarmenNoReturnRange = 80.0f;

// The log's "no return" range: a SICK LMS writes a beam without an echo as its saturation value,
// the largest reading of the log (81.91 m at 8191 mm full scale; some logs were capped at 50 or
// 51.1 m when they were converted). Readings within kCarmenSaturationBand of the largest one are
// that value as the log stored it (51.05 and 51.1 in one log, 81.87 to 81.91 in another: the
// conversions round differently), so they are no returns too. At most kCarmenNoReturnRange.
inline constexpr float kCarmenSaturationBand = 0.01f;  // fraction of the largest reading
float carmen_no_return_range(const CarmenLog& log);

// Ranges >= no_return_range (m) are "no return" and dropped. The beam layout is the log's
// (flaser_geometry of its beam count and field of view).
// `after_scan`, if given, is called with the number of scans mapped so far after each one (the
// progress line of refmap-eval carmen).
CarmenEvalReport evaluate_carmen(const CarmenLog& log, const slam::TsdSlam2dOptions& options,
                                 float no_return_range = kCarmenNoReturnRange,
                                 const std::function<void(std::size_t)>& after_scan = {});

ErrorStats error_stats(std::vector<double> values);

}  // namespace refmap::eval
