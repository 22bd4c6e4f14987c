// outlierFilter() over a subset of one sweep's echoes, with the per-echo rule of outlier_rule.hpp.
// Internal to refmap_prefilter3d: it includes PCL.
//
// Neighbours are counted among the subset's own echoes, within the echo's radius (the set a
// radius search on the subset gives). Most echoes settle it from the organised sweep alone: the
// echoes of the nearby lines and beams (a window the lattice spacings size) within the radius are
// a subset of all within it, so once they reach the count the echo is kept without a search.
// Only the rest (specks, edges, sparse or oblique patches) ask PCL's k-d tree, built once per
// call and only if one is needed. Same kept set as a search for every echo, up to float rounding
// at the radius; in the test room 99.7 % of the echoes never search (85 % with the fixed rule).
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "pipeline/prefilter3d/outlier_rule.hpp"
#include "pipeline/sweep/sweep_assembler.hpp"

namespace refmap::pipeline::prefilter3d {

class OrganisedOutlierFilter {
 public:
  using Point = pcl::PointXYZI;
  using Cloud = pcl::PointCloud<Point>;

  explicit OrganisedOutlierFilter(const OutlierRule& rule) : rule_(rule) {}

  // The sweep's layout and geometry: its line step (from its angles) and, per line, the rig axis
  // (robot +x at the line's time through the optical centre moved with the robot). `sweep` must
  // outlive the filter() calls.
  void set_sweep(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot);

  // `kept` (ascending): the points of `cloud` with enough neighbours among the cloud's points;
  // point i is the sweep's slot `slots[i]`.
  void filter(const Cloud::Ptr& cloud, const std::vector<std::uint32_t>& slots, pcl::Indices& kept);

  // Echoes decided by the k-d tree in the last filter() call (the others by the window).
  std::uint64_t tree_queries() const { return tree_queries_; }

 private:
  struct Axis {
    Eigen::Vector3f point{0.0f, 0.0f, 0.0f}, direction{1.0f, 0.0f, 0.0f};
    bool known = false;
  };
  int window_count(const Cloud& cloud, std::uint32_t slot, const Eigen::Vector3f& p, float radius,
                   int lines_each_side, int beams_each_side, int needed) const;

  OutlierRule rule_;
  const sweep::Sweep* sweep_ = nullptr;
  std::vector<Axis> axes_;                // per line
  std::vector<std::int32_t> slot_index_;  // per sweep slot: its point in the cloud, or -1
  pcl::search::KdTree<Point>::Ptr tree_{new pcl::search::KdTree<Point>(false)};
  pcl::Indices found_;
  std::vector<float> distances_;
  std::uint64_t tree_queries_ = 0;
};

}  // namespace refmap::pipeline::prefilter3d
