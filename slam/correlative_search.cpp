#include "slam/correlative_search.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::slam {

namespace {

// Keeps the best kCandidates, suppressing a new one near (within one step of) a kept one.
void offer(std::array<SearchCandidate, CorrelativeSearch::kCandidates>& best,
           const SearchCandidate& c, float step_t, float step_r) {
  for (auto& b : best) {
    if (b.score <= 0.0f) continue;
    const bool near = std::abs(b.pose.x - c.pose.x) <= 1.01 * step_t &&
                      std::abs(b.pose.y - c.pose.y) <= 1.01 * step_t &&
                      std::abs(wrap_angle(b.pose.yaw - c.pose.yaw)) <= 1.01 * step_r;
    if (near) {
      if (c.score > b.score) b = c;
      std::sort(best.begin(), best.end(),
                [](const auto& l, const auto& r) { return l.score > r.score; });
      return;
    }
  }
  if (c.score <= best.back().score) return;
  best.back() = c;
  std::sort(best.begin(), best.end(),
            [](const auto& l, const auto& r) { return l.score > r.score; });
}

}  // namespace

CorrelativeSearch::CorrelativeSearch(const CorrelativeSearchOptions& options) : options_(options) {
  rotated_.reserve(static_cast<std::size_t>(options.max_points) + 1);
}

std::array<SearchCandidate, CorrelativeSearch::kCandidates> CorrelativeSearch::search(
    const TsdGrid& grid, std::span<const Eigen::Vector2f> points, const Pose2& prediction) {
  std::array<SearchCandidate, kCandidates> best{};
  if (points.empty()) return best;
  const std::size_t stride =
      std::max<std::size_t>(1, (points.size() + static_cast<std::size_t>(options_.max_points) - 1) /
                                   static_cast<std::size_t>(options_.max_points));
  const int nt = static_cast<int>(options_.window_translation / options_.step_translation);
  const int nr = static_cast<int>(options_.window_rotation / options_.step_rotation);
  const float inv_cell = 1.0f / grid.cell_size();
  const Eigen::Vector2f g_centre = grid.to_grid(prediction * Eigen::Vector2f::Zero());
  for (int ir = -nr; ir <= nr; ++ir) {
    const double yaw = prediction.yaw + ir * static_cast<double>(options_.step_rotation);
    const float c = static_cast<float>(std::cos(yaw)), s = static_cast<float>(std::sin(yaw));
    rotated_.clear();
    for (std::size_t i = 0; i < points.size(); i += stride) {
      const Eigen::Vector2f& p = points[i];
      rotated_.push_back(g_centre +
                         inv_cell * Eigen::Vector2f(c * p.x() - s * p.y(), s * p.x() + c * p.y()));
    }
    const float norm = 1.0f / static_cast<float>(rotated_.size());
    for (int iy = -nt; iy <= nt; ++iy) {
      const float oy = static_cast<float>(iy) * options_.step_translation * inv_cell;
      for (int ix = -nt; ix <= nt; ++ix) {
        const float ox = static_cast<float>(ix) * options_.step_translation * inv_cell;
        float score = 0.0f;
        for (const auto& g : rotated_) {
          const TsdCell* cell = grid.cell(floor_to_int((g.x() + ox)), floor_to_int((g.y() + oy)));
          if (cell != nullptr && cell->weight > 0.0f) score += 1.0f - std::abs(cell->tsd);
        }
        const Pose2 pose{prediction.x + ix * static_cast<double>(options_.step_translation),
                         prediction.y + iy * static_cast<double>(options_.step_translation),
                         wrap_angle(yaw)};
        const double dt2 = (ix * ix + iy * iy) * static_cast<double>(options_.step_translation) *
                           static_cast<double>(options_.step_translation);
        const double dr = ir * static_cast<double>(options_.step_rotation);
        const float penalty = options_.tie_break * static_cast<float>(dt2 + 4.0 * dr * dr);
        offer(best, {pose, score * norm - penalty}, options_.step_translation,
              options_.step_rotation);
      }
    }
  }
  return best;
}

}  // namespace refmap::slam
