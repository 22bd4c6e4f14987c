#include "tools/sim/segment_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace refmap::sim {

std::optional<double> intersect(Vec2 o, Vec2 d, const Segment& s, double t_min) {
  const Vec2 e = s.b - s.a;
  const double denom = cross(d, e);
  if (std::abs(denom) < 1e-15) return std::nullopt;  // parallel: grazing rays see nothing
  const Vec2 ao = s.a - o;
  const double t = cross(ao, e) / denom;
  const double u = cross(ao, d) / denom;
  if (t <= t_min || u < 0.0 || u > 1.0) return std::nullopt;
  return t;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Does segment s touch the axis-aligned box [lo, hi] (with a small margin)?
bool touches_box(const Segment& s, Vec2 lo, Vec2 hi) {
  constexpr double m = 1e-9;
  if (std::max(s.a.x, s.b.x) < lo.x - m || std::min(s.a.x, s.b.x) > hi.x + m) return false;
  if (std::max(s.a.y, s.b.y) < lo.y - m || std::min(s.a.y, s.b.y) > hi.y + m) return false;
  // Separating axis along the segment normal: all corners strictly on one side.
  const Vec2 corners[4] = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
  int pos = 0;
  int neg = 0;
  const double tol = 1e-9 * (hi.x - lo.x + 1.0);
  for (const Vec2& c : corners) {
    const double side = dot(c - s.a, s.normal);
    pos += side > -tol;
    neg += side < tol;
  }
  return pos > 0 && neg > 0;
}

}  // namespace

SegmentGrid::SegmentGrid(std::vector<Segment> segments) : segments_(std::move(segments)) {
  if (segments_.empty()) return;
  Vec2 lo{kInf, kInf};
  Vec2 hi{-kInf, -kInf};
  for (const Segment& s : segments_) {
    lo = {std::min({lo.x, s.a.x, s.b.x}), std::min({lo.y, s.a.y, s.b.y})};
    hi = {std::max({hi.x, s.a.x, s.b.x}), std::max({hi.y, s.a.y, s.b.y})};
  }
  // About two cells per segment, cells of at least 0.2 m, at most 512 a side.
  const double w = hi.x - lo.x + 1e-3;
  const double h = hi.y - lo.y + 1e-3;
  cell_ = std::max(0.2, std::sqrt(w * h / (2.0 * static_cast<double>(segments_.size()))));
  cell_ = std::max(cell_, std::max(w, h) / 512.0);
  nx_ = static_cast<int>(std::ceil(w / cell_)) + 1;
  ny_ = static_cast<int>(std::ceil(h / cell_)) + 1;
  origin_ = {lo.x - 0.5 * cell_, lo.y - 0.5 * cell_};

  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx_ * ny_));
  for (std::uint32_t i = 0; i < segments_.size(); ++i) {
    const Segment& s = segments_[i];
    const auto cell_of = [&](double v, double o) {
      return static_cast<int>(std::floor((v - o) / cell_));
    };
    const int x0 = std::clamp(cell_of(std::min(s.a.x, s.b.x), origin_.x), 0, nx_ - 1);
    const int x1 = std::clamp(cell_of(std::max(s.a.x, s.b.x), origin_.x), 0, nx_ - 1);
    const int y0 = std::clamp(cell_of(std::min(s.a.y, s.b.y), origin_.y), 0, ny_ - 1);
    const int y1 = std::clamp(cell_of(std::max(s.a.y, s.b.y), origin_.y), 0, ny_ - 1);
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const Vec2 clo{origin_.x + ix * cell_, origin_.y + iy * cell_};
        if (touches_box(s, clo, {clo.x + cell_, clo.y + cell_}))
          cells[static_cast<std::size_t>(iy * nx_ + ix)].push_back(i);
      }
  }
  cell_start_.reserve(cells.size() + 1);
  cell_start_.push_back(0);
  for (const auto& c : cells) {
    cell_items_.insert(cell_items_.end(), c.begin(), c.end());
    cell_start_.push_back(static_cast<std::uint32_t>(cell_items_.size()));
  }
}

std::optional<RayHit> SegmentGrid::first_hit_brute_force(Vec2 o, Vec2 d, double t_max,
                                                         std::uint32_t skip) const {
  std::optional<RayHit> best;
  for (std::uint32_t i = 0; i < segments_.size(); ++i) {
    if (i == skip) continue;
    const auto t = intersect(o, d, segments_[i], kTMin);
    if (t && *t <= t_max && (!best || *t < best->t)) best = RayHit{*t, i};
  }
  return best;
}

std::optional<RayHit> SegmentGrid::first_hit(Vec2 o, Vec2 d, double t_max,
                                             std::uint32_t skip) const {
  if (segments_.empty()) return std::nullopt;
  // Clip the ray to the grid box (slab method).
  const Vec2 lo = origin_;
  const Vec2 hi{origin_.x + nx_ * cell_, origin_.y + ny_ * cell_};
  double t_enter = 0.0;
  double t_exit = t_max;
  const double ox[2] = {o.x, o.y};
  const double dx[2] = {d.x, d.y};
  const double lx[2] = {lo.x, lo.y};
  const double hx[2] = {hi.x, hi.y};
  for (int k = 0; k < 2; ++k) {
    if (dx[k] == 0.0) {
      if (ox[k] < lx[k] || ox[k] > hx[k]) return std::nullopt;
      continue;
    }
    double t0 = (lx[k] - ox[k]) / dx[k];
    double t1 = (hx[k] - ox[k]) / dx[k];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  if (t_enter > t_exit) return std::nullopt;

  const Vec2 p = o + t_enter * d;
  int ix = std::clamp(static_cast<int>(std::floor((p.x - lo.x) / cell_)), 0, nx_ - 1);
  int iy = std::clamp(static_cast<int>(std::floor((p.y - lo.y) / cell_)), 0, ny_ - 1);
  const int step_x = d.x > 0.0 ? 1 : -1;
  const int step_y = d.y > 0.0 ? 1 : -1;
  const double dt_x = d.x != 0.0 ? cell_ / std::abs(d.x) : kInf;
  const double dt_y = d.y != 0.0 ? cell_ / std::abs(d.y) : kInf;
  double next_x = d.x != 0.0 ? (lo.x + (ix + (step_x > 0 ? 1 : 0)) * cell_ - o.x) / d.x : kInf;
  double next_y = d.y != 0.0 ? (lo.y + (iy + (step_y > 0 ? 1 : 0)) * cell_ - o.y) / d.y : kInf;

  constexpr double kCellSlack = 1e-9;  // a hit on a cell border belongs to both cells
  for (;;) {
    const double cell_exit = std::min(next_x, next_y);
    const std::size_t c = static_cast<std::size_t>(iy * nx_ + ix);
    std::optional<RayHit> best;
    for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      const std::uint32_t i = cell_items_[k];
      if (i == skip) continue;
      const auto t = intersect(o, d, segments_[i], kTMin);
      if (t && *t <= t_max && *t <= cell_exit + kCellSlack && (!best || *t < best->t))
        best = RayHit{*t, i};
    }
    if (best) return best;
    if (cell_exit > t_exit) return std::nullopt;
    if (next_x < next_y) {
      ix += step_x;
      next_x += dt_x;
      if (ix < 0 || ix >= nx_) return std::nullopt;
    } else {
      iy += step_y;
      next_y += dt_y;
      if (iy < 0 || iy >= ny_) return std::nullopt;
    }
  }
}

}  // namespace refmap::sim
