// The 3D Pre-Filter (thesis section 6.2.2, Algorithm 14-17): per sweep, masks the echoes on
// mirrors and glass ("surface") and behind them ("affected"), finds those objects as rectangles
// and, unlike the 2D Pre-Filter, already tells mirror from glass by the three votes, since a
// sweep sees a whole surface. PCL does the point-cloud work inside; this header does not include
// it (the daemon and the 2D path do not pay PCL's compile time).
//
// Frame: the sweep's world frame (pipeline/sweep/sweep_assembler.hpp); metres, radians.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "pipeline/masked_scan.hpp"  // EchoLabel: the 2D Pre-Filter's labels
#include "pipeline/prefilter3d/plane_geometry.hpp"
#include "pipeline/prefilter3d/prefilter3d_options.hpp"
#include "pipeline/prefilter3d/votes3d.hpp"
#include "pipeline/sweep/sweep_assembler.hpp"

namespace refmap::pipeline::prefilter3d {

struct Object3d {
  int id = 0;  // index in Prefilter3dResult::objects, the order they were found in
  ObjectKind kind = ObjectKind::kUnknown;
  float confidence = 0.0f;  // decide()'s
  PlaneRect rect;           // centre, normal (towards the sweep origin), u, v, width, height
  std::array<Eigen::Vector3f, 4> corners{};  // rect.corners()
  Votes3 votes;             // each with its value
  int plane_inliers = 0;    // surface echoes on the fitted plane (after merging)
  int surface_points = 0;   // echoes labelled surface in its cone, after the re-mask
  int behind_points = 0;    // echoes labelled affected in its cone
};

struct Prefilter3dCounters {
  std::uint64_t echoes = 0;            // slots with an echo
  std::uint64_t out_of_range = 0;      // distanceThresFilter()
  std::uint64_t robot_body = 0;        // boxFilter()
  std::uint64_t outliers = 0;          // outlierFilter() on all echoes
  std::uint64_t outlier_tree_queries = 0;  // echoes of both outlier passes the k-d tree decided
  std::uint64_t double_echo_beams = 0; // beams split into surface / affected by identifyReflections()
  std::uint64_t surface_echoes = 0;    // their surface echoes
  std::uint64_t surface_outliers = 0;  // outlierFilter() on the surface echoes
  std::uint64_t clusters = 0;          // Euclidean clusters of surface echoes
  std::uint64_t planes = 0;            // RANSAC planes with enough inliers
  std::uint64_t merged_planes = 0;     // planes fused into an earlier one
  std::uint64_t dropped_planes = 0;    // beyond max_objects
  std::uint64_t degenerate_planes = 0; // narrower than the inlier slab: normal not determined
  std::uint64_t lines_without_pose = 0;  // box filter skipped (no robot pose for the line)
  // Final labels.
  std::uint64_t valid = 0, surface = 0, affected = 0, invalid = 0;
};

// CPU time (of the calling thread) of each step of the last filter() call (ms), for the
// benchmark and the logs.
struct Prefilter3dTimings {
  double receive_ms = 0.0;      // distanceThresFilter() and the PCL cloud
  double box_ms = 0.0;          // boxFilter()
  double outliers_ms = 0.0;     // outlierFilter() on all echoes
  double reflections_ms = 0.0;  // identifyReflections()
  double surface_outliers_ms = 0.0;  // outlierFilter() on the surface echoes
  double clusters_ms = 0.0;     // Euclidean clustering
  double planes_ms = 0.0;       // RANSAC, corners, merging
  double remask_ms = 0.0;       // cleanScanTuple()
  double votes_ms = 0.0;        // analyzeObjectType()
  double total_ms = 0.0;
};

struct Prefilter3dResult {
  // Per sweep slot, in Sweep::points' order (empty slots: invalid).
  std::vector<EchoLabel> labels;
  // Per slot: the object whose cone decided a surface / affected label, else -1.
  std::vector<std::int16_t> object;
  std::vector<Object3d> objects;
  Prefilter3dCounters counters;
  Prefilter3dTimings timings;
};

// One instance per stage thread: it owns PCL's clouds and the scratch buffers.
class Prefilter3d {
 public:
  // `options` must pass validate() (the configuration layer checks once, at load).
  explicit Prefilter3d(const PreFilter3dOptions& options);
  ~Prefilter3d();
  Prefilter3d(const Prefilter3d&) = delete;
  Prefilter3d& operator=(const Prefilter3d&) = delete;

  // Algorithm 14 on one sweep; overwrites all of `out` (its vectors keep their capacity).
  // `robot` places the box filter: the robot pose at each line's middle beam time. Deterministic
  // in (options, sweep, poses).
  void filter(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
              Prefilter3dResult& out);

  const PreFilter3dOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace refmap::pipeline::prefilter3d
