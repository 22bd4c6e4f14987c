// Nearest model point within a radius, by a uniform bucket grid over the model (world frame).
// Rebuilt once per scan; buffers keep their capacity, so rebuilding does not allocate after the
// first scans.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

namespace refmap::slam {

class ModelIndex {
 public:
  // bucket: m, at least the largest query radius (queries look at 3 x 3 buckets).
  explicit ModelIndex(float bucket = 0.3f, int max_buckets_per_axis = 512)
      : bucket_(bucket), max_axis_(max_buckets_per_axis) {}

  void build(std::span<const Eigen::Vector2f> points);

  // Index of the nearest point within max_dist (<= bucket size), or -1.
  int nearest(const Eigen::Vector2f& q, float max_dist) const;

 private:
  float bucket_;
  int max_axis_;
  float cell_ = 0.3f;  // m: bucket used by the current build (grows for huge models)
  Eigen::Vector2f lo_{0.0f, 0.0f};
  int nx_ = 0, ny_ = 0;
  std::span<const Eigen::Vector2f> points_;
  std::vector<int> start_;  // CSR: bucket b holds items_[start_[b], start_[b + 1])
  std::vector<int> items_;
  std::vector<int> bucket_of_;
};

}  // namespace refmap::slam
