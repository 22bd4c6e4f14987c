#include "slam/correlative_search.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace refmap::slam {

namespace {

bool by_score(const auto& l, const auto& r) { return l.score > r.score; }

}  // namespace

CorrelativeSearch::CorrelativeSearch(const CorrelativeSearchOptions& options)
    : options_(options),
      configured_(options),
      levels_(static_cast<std::size_t>(std::max(1, options.levels))) {}

void CorrelativeSearch::set_window(float translation, float rotation) {
  options_.window_translation = translation;
  options_.window_rotation = rotation;
  const float t = configured_.window_translation / std::max(translation, 1e-3f);
  const float r = configured_.window_rotation / std::max(rotation, 1e-3f);
  options_.prior_translation = configured_.prior_translation * t * t;
  options_.prior_rotation = configured_.prior_rotation * r * r;
}

// Finest level: the best 1 - |tsd| of the k x k TSD cells in each match cell; the match grid's
// corner is TSD cell (bx, by) and one match cell is k TSD cells wide.
void CorrelativeSearch::build_field(const TsdGrid& grid, const Eigen::Vector2f& corner_cells,
                                    float cells_wide) {
  const int k = std::max(1, static_cast<int>(std::lround(options_.resolution / grid.cell_size())));
  nx_ = ny_ = static_cast<int>(std::ceil(cells_wide / static_cast<float>(k))) + 1;
  const int bx = floor_to_int(corner_cells.x()), by = floor_to_int(corner_cells.y());
  const float sharpen = std::max(1.0f, grid.truncation() / options_.field_width);
  std::vector<float>& f = levels_[0];
  f.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), 0.0f);
  for (int y = 0; y < ny_; ++y) {
    for (int ty = 0; ty < k; ++ty) {
      const int iy = by + y * k + ty;
      for (int x = 0; x < nx_; ++x) {
        float& v = f[static_cast<std::size_t>(y * nx_ + x)];
        for (int tx = 0; tx < k; ++tx) {
          const TsdCell* c = grid.cell(bx + x * k + tx, iy);
          const bool known = c != nullptr && c->weight > 0.0f;
          // Unknown subcells score 0; a match cell scores free_score only when all its known
          // subcells are free ones (the max below keeps any surface or unknown subcell).
          const float cs = !known ? 0.0f
                           : c->tsd >= options_.free_tsd
                               ? options_.free_score
                               : std::max(0.0f, 1.0f - std::abs(c->tsd) * sharpen);
          v = (ty == 0 && tx == 0) ? cs : std::max(v, cs);
        }
      }
    }
  }
  // Level h: max of level h-1 at (x, y), (x + s, y), (x, y + s), (x + s, y + s), s = 2^(h-1).
  for (std::size_t h = 1; h < levels_.size(); ++h) {
    const std::vector<float>& lo = levels_[h - 1];
    std::vector<float>& hi = levels_[h];
    hi.resize(lo.size());
    const int s = 1 << (h - 1);
    for (int y = 0; y < ny_; ++y) {
      const bool y2 = y + s < ny_;
      for (int x = 0; x < nx_; ++x) {
        const std::size_t i = static_cast<std::size_t>(y * nx_ + x);
        float v = lo[i];
        if (x + s < nx_) v = std::max(v, lo[i + static_cast<std::size_t>(s)]);
        if (y2) {
          const std::size_t j = i + static_cast<std::size_t>(s * nx_);
          v = std::max(v, lo[j]);
          if (x + s < nx_) v = std::max(v, lo[j + static_cast<std::size_t>(s)]);
        }
        hi[i] = v;
      }
    }
  }
}

float CorrelativeSearch::score(int level, const Node& n) const {
  const std::vector<float>& f = levels_[static_cast<std::size_t>(level)];
  const auto first =
      cells_.begin() + static_cast<std::ptrdiff_t>(n.rotation) * points_per_rotation_;
  float sum = 0.0f;
  const float* w = weights_.data();
  for (auto it = first; it != first + points_per_rotation_; ++it, ++w) {
    const int x = it->x() + n.x, y = it->y() + n.y;
    if (x >= 0 && y >= 0 && x < nx_ && y < ny_)
      sum += *w * f[static_cast<std::size_t>(y * nx_ + x)];
  }
  return sum - prior(level, n);
}

// Motion prior in score units, the least over the node's offsets (a bound above level 0).
float CorrelativeSearch::prior(int level, const Node& n) const {
  const int w = (1 << level) - 1;
  const auto nearest = [w](int lo) { return lo > 0 ? lo : (lo + w < 0 ? lo + w : 0); };
  const float dx = static_cast<float>(nearest(n.x)) * res_,
              dy = static_cast<float>(nearest(n.y)) * res_;
  const float dr = static_cast<float>(n.rotation - rotations_) * options_.step_rotation;
  return static_cast<float>(points_per_rotation_) *
         (options_.prior_translation * (dx * dx + dy * dy) + options_.prior_rotation * dr * dr);
}

// Depth-first branch and bound: `nodes` (sorted, best first) are expanded while their bound
// beats the best leaf found so far.
CorrelativeSearch::Node CorrelativeSearch::descend(std::vector<Node>& nodes, int level,
                                                   float floor) {
  Node best{-1, 0, 0, floor};
  if (level == 0) return !nodes.empty() && nodes.front().score > floor ? nodes.front() : best;
  const int half = 1 << (level - 1);
  std::vector<Node> children;
  children.reserve(4);
  for (const Node& n : nodes) {
    if (n.score <= best.score) break;
    children.clear();
    for (int dy = 0; dy <= half; dy += half) {
      for (int dx = 0; dx <= half; dx += half) {
        Node c{n.rotation, n.x + dx, n.y + dy, 0.0f};
        if (c.x > window_cells_ || c.y > window_cells_) continue;
        c.score = score(level - 1, c);
        children.push_back(c);
      }
    }
    std::sort(children.begin(), children.end(), by_score<Node, Node>);
    const Node r = descend(children, level - 1, best.score);
    if (r.score > best.score) best = r;
  }
  return best;
}

SearchCandidate CorrelativeSearch::search(const TsdGrid& grid,
                                          std::span<const Eigen::Vector2f> points,
                                          const Pose2& prediction) {
  SearchCandidate out;
  out.pose = prediction;
  const float max_r2 = options_.max_range * options_.max_range;
  std::size_t usable = 0;
  float reach = 0.0f;
  for (const auto& p : points) {
    if (p.squaredNorm() <= max_r2) {
      ++usable;
      reach = std::max(reach, p.norm());
    }
  }
  if (usable == 0) return out;
  const std::size_t max_points = static_cast<std::size_t>(std::max(1, options_.max_points));
  const std::size_t stride = (usable + max_points - 1) / max_points;

  const int k = std::max(1, static_cast<int>(std::lround(options_.resolution / grid.cell_size())));
  const float res = static_cast<float>(k) * grid.cell_size();
  res_ = res;
  window_cells_ = static_cast<int>(std::ceil(options_.window_translation / res));
  const int top = static_cast<int>(levels_.size()) - 1;
  // The field spans every cell a used point can reach in the window (and the top nodes' width).
  const float radius = reach + options_.window_translation + static_cast<float>(2 << top) * res;
  const Eigen::Vector2f centre(static_cast<float>(prediction.x), static_cast<float>(prediction.y));
  const Eigen::Vector2f corner =
      grid.to_grid(centre) - Eigen::Vector2f::Constant(radius / grid.cell_size());
  build_field(grid, corner, 2.0f * radius / grid.cell_size());
  const Eigen::Vector2f corner_cells(static_cast<float>(floor_to_int(corner.x())),
                                     static_cast<float>(floor_to_int(corner.y())));

  const int nr = static_cast<int>(options_.window_rotation / options_.step_rotation);
  rotations_ = nr;
  points_per_rotation_ = 0;
  cells_.clear();
  for (int ir = -nr; ir <= nr; ++ir) {
    const double yaw = prediction.yaw + ir * static_cast<double>(options_.step_rotation);
    const Pose2 pose{prediction.x, prediction.y, yaw};
    std::size_t used = 0;
    for (const auto& p : points) {
      if (p.squaredNorm() > max_r2 || used++ % stride != 0) continue;
      const Eigen::Vector2f g = (grid.to_grid(pose * p) - corner_cells) / static_cast<float>(k);
      cells_.emplace_back(floor_to_int(g.x()), floor_to_int(g.y()));
    }
  }
  points_per_rotation_ = static_cast<int>(cells_.size()) / (2 * nr + 1);
  weights_.assign(static_cast<std::size_t>(points_per_rotation_), 1.0f);
  if (options_.range_weight && points_per_rotation_ > 0) {
    std::size_t used = 0, i = 0;
    double sum = 0.0;
    for (const auto& p : points) {
      if (p.squaredNorm() > max_r2 || used++ % stride != 0) continue;
      weights_[i++] = p.norm();
      sum += p.norm();
    }
    const float mean = static_cast<float>(sum / static_cast<double>(points_per_rotation_));
    if (mean > 0.0f) {
      for (float& v : weights_) v /= mean;
    }
  }

  std::vector<Node> nodes;
  const int width = 1 << top;
  for (int r = 0; r <= 2 * nr; ++r) {
    for (int y = -window_cells_; y <= window_cells_; y += width) {
      for (int x = -window_cells_; x <= window_cells_; x += width) {
        Node n{r, x, y, 0.0f};
        n.score = score(top, n);
        nodes.push_back(n);
      }
    }
  }
  std::sort(nodes.begin(), nodes.end(), by_score<Node, Node>);
  const float floor = options_.min_score * static_cast<float>(points_per_rotation_);
  const Node best = descend(nodes, top, floor);
  if (best.rotation < 0) return out;
  out.found = true;
  out.score = best.score / static_cast<float>(points_per_rotation_);  // prior included
  out.pose = {prediction.x + best.x * static_cast<double>(res),
              prediction.y + best.y * static_cast<double>(res),
              wrap_angle(prediction.yaw +
                         (best.rotation - nr) * static_cast<double>(options_.step_rotation))};
  return out;
}

}  // namespace refmap::slam
