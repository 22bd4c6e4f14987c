#include "slam/model_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace refmap::slam {

void ModelIndex::build(std::span<const Eigen::Vector2f> points) {
  points_ = points;
  nx_ = ny_ = 0;
  if (points.empty()) return;
  Eigen::Vector2f lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const float extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  cell_ = std::max(bucket_, extent / static_cast<float>(max_axis_ - 1));
  lo_ = lo;
  nx_ = static_cast<int>((hi.x() - lo.x()) / cell_) + 1;
  ny_ = static_cast<int>((hi.y() - lo.y()) / cell_) + 1;
  start_.assign(static_cast<std::size_t>(nx_ * ny_ + 1), 0);
  bucket_of_.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int bx = std::min(nx_ - 1, static_cast<int>((points[i].x() - lo_.x()) / cell_));
    const int by = std::min(ny_ - 1, static_cast<int>((points[i].y() - lo_.y()) / cell_));
    bucket_of_[i] = by * nx_ + bx;
    ++start_[static_cast<std::size_t>(bucket_of_[i] + 1)];
  }
  for (std::size_t b = 1; b < start_.size(); ++b) start_[b] += start_[b - 1];
  items_.resize(points.size());
  // Counting sort; start_[b] is used as the fill cursor, then restored.
  for (std::size_t i = 0; i < points.size(); ++i) {
    items_[static_cast<std::size_t>(start_[static_cast<std::size_t>(bucket_of_[i])]++)] =
        static_cast<int>(i);
  }
  for (std::size_t b = start_.size() - 1; b > 0; --b) start_[b] = start_[b - 1];
  start_[0] = 0;
}

int ModelIndex::nearest(const Eigen::Vector2f& q, float max_dist) const {
  if (nx_ == 0) return -1;
  const int bx = static_cast<int>(std::floor((q.x() - lo_.x()) / cell_));
  const int by = static_cast<int>(std::floor((q.y() - lo_.y()) / cell_));
  int best = -1;
  float best_d2 = max_dist * max_dist;
  for (int y = std::max(0, by - 1); y <= std::min(ny_ - 1, by + 1); ++y) {
    for (int x = std::max(0, bx - 1); x <= std::min(nx_ - 1, bx + 1); ++x) {
      const int b = y * nx_ + x;
      for (int k = start_[static_cast<std::size_t>(b)]; k < start_[static_cast<std::size_t>(b + 1)];
           ++k) {
        const int i = items_[static_cast<std::size_t>(k)];
        const float d2 = (points_[static_cast<std::size_t>(i)] - q).squaredNorm();
        if (d2 < best_d2) {
          best_d2 = d2;
          best = i;
        }
      }
    }
  }
  return best;
}

}  // namespace refmap::slam
