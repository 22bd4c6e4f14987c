#include "slam/mirror_shadow.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

namespace refmap::slam {

namespace {

constexpr std::uint8_t kShadow = 1;         // crossed by a ray through the mirror
constexpr std::uint8_t kDirectFree = 2;     // crossed by a direct beam before its end
constexpr std::uint8_t kDirectSurface = 4;  // a surface seen directly from >= 2 viewpoints

// The cells of a box (inclusive), one byte each.
class CellMask {
 public:
  CellMask(int x0, int y0, int x1, int y1)
      : x0_(x0),
        y0_(y0),
        w_(std::max(0, x1 - x0 + 1)),
        h_(std::max(0, y1 - y0 + 1)),
        bits_(static_cast<std::size_t>(w_) * static_cast<std::size_t>(h_), 0) {}
  bool contains(int ix, int iy) const {
    return ix >= x0_ && iy >= y0_ && ix < x0_ + w_ && iy < y0_ + h_;
  }
  void set(int ix, int iy, std::uint8_t bit) {
    if (contains(ix, iy)) bits_[index(ix, iy)] |= bit;
  }
  std::uint8_t at(int ix, int iy) const { return contains(ix, iy) ? bits_[index(ix, iy)] : 0; }
  int x0() const { return x0_; }
  int y0() const { return y0_; }
  int x1() const { return x0_ + w_ - 1; }
  int y1() const { return y0_ + h_ - 1; }

 private:
  std::size_t index(int ix, int iy) const {
    return static_cast<std::size_t>(iy - y0_) * static_cast<std::size_t>(w_) +
           static_cast<std::size_t>(ix - x0_);
  }
  int x0_, y0_, w_, h_;
  std::vector<std::uint8_t> bits_;
};

// The part of a through-mirror ray that lies behind the mirror, with its cone.
struct ShadowRay {
  Eigen::Vector2f origin, dir;  // dir unit
  float t0, t1;                 // from the crossing to the end plus the band (m)
  float length;                 // origin -> reported point (m)
  float end_radius;
};

// Half the width of a beam at distance t from its origin: its footprint (range x angular
// step), the cone to the cell its end is known within, and at least half a grid cell.
float half_width(const ShadowRay& r, float t, float cell, float increment) {
  const float cone = r.length > 0.0f ? r.end_radius * std::min(t, r.length) / r.length : 0.0f;
  return std::max({0.5f * cell, 0.5f * std::min(t, r.length) * increment, cone});
}

// [t_in, t_out] of origin + t * dir (t in [0, t_max]) inside the box [lo, hi]; nullopt if
// outside (Liang-Barsky).
std::optional<std::pair<float, float>> clip(const Eigen::Vector2f& origin,
                                            const Eigen::Vector2f& dir, float t_max,
                                            const Eigen::Vector2f& lo, const Eigen::Vector2f& hi) {
  float t_in = 0.0f, t_out = t_max;
  for (int k = 0; k < 2; ++k) {
    if (std::abs(dir[k]) < 1e-12f) {
      if (origin[k] < lo[k] || origin[k] > hi[k]) return std::nullopt;
      continue;
    }
    float ta = (lo[k] - origin[k]) / dir[k], tb = (hi[k] - origin[k]) / dir[k];
    if (ta > tb) std::swap(ta, tb);
    t_in = std::max(t_in, ta);
    t_out = std::min(t_out, tb);
    if (t_in > t_out) return std::nullopt;
  }
  return std::make_pair(t_in, t_out);
}

}  // namespace

ShadowEraseCount erase_mirror_shadow(TsdGrid& grid, const Eigen::Vector2f& a,
                                     const Eigen::Vector2f& b, std::span<const SightLine> through,
                                     const DirectEvidence* direct, const ShadowOptions& options) {
  ShadowEraseCount count;
  const float cell = grid.cell_size();
  const float band = grid.truncation();  // the grid wrote this much behind a phantom surface
  const float step = 0.5f * cell;

  // 1. The rays that went through the mirror, from where they crossed its line.
  SightCrossingOptions crossing_options;
  crossing_options.segment_margin_m = options.segment_margin_m;
  crossing_options.beam_increment = options.beam_increment;
  std::vector<ShadowRay> rays;
  Eigen::Vector2f lo(std::numeric_limits<float>::max(), std::numeric_limits<float>::max());
  Eigen::Vector2f hi = -lo;
  for (const SightLine& s : through) {
    const Eigen::Vector2f d = s.to - s.from;
    const float length = d.norm();
    if (!(length > 0.0f) || !s.from.allFinite() || !s.to.allFinite()) continue;
    const auto crossing = sight_line_through(s, a, b, crossing_options);
    if (!crossing) continue;
    const ShadowRay r{s.from, d / length, *crossing, length + band, length, s.end_radius_m};
    const float w = half_width(r, r.t1, cell, options.beam_increment);
    for (const float t : {r.t0, r.t1}) {
      const Eigen::Vector2f p = r.origin + t * r.dir;
      lo = lo.cwiseMin(p - Eigen::Vector2f::Constant(w));
      hi = hi.cwiseMax(p + Eigen::Vector2f::Constant(w));
    }
    rays.push_back(r);
  }
  count.through_rays = rays.size();
  if (rays.empty()) return count;

  // Only known cells are erased: the box stops at the allocated partitions.
  const CellBox mapped = grid.allocated_bounds();
  const Eigen::Vector2f g_lo = grid.to_grid(lo), g_hi = grid.to_grid(hi);
  CellMask mask(std::max(mapped.min_x, floor_to_int(g_lo.x())),
                std::max(mapped.min_y, floor_to_int(g_lo.y())),
                std::min(mapped.max_x, floor_to_int(g_hi.x())),
                std::min(mapped.max_y, floor_to_int(g_hi.y())));
  if (mask.x1() < mask.x0() || mask.y1() < mask.y0()) return count;
  const Eigen::Vector2f box_lo =
      grid.cell_centre(mask.x0(), mask.y0()) - Eigen::Vector2f::Constant(cell);
  const Eigen::Vector2f box_hi =
      grid.cell_centre(mask.x1(), mask.y1()) + Eigen::Vector2f::Constant(cell);
  const auto mark = [&](const Eigen::Vector2f& p, std::uint8_t bit) {
    const Eigen::Vector2f g = grid.to_grid(p);
    mask.set(floor_to_int(g.x()), floor_to_int(g.y()), bit);
  };

  for (const ShadowRay& r : rays) {
    const Eigen::Vector2f across(-r.dir.y(), r.dir.x());
    for (float t = r.t0; t <= r.t1; t += step) {
      const Eigen::Vector2f c = r.origin + t * r.dir;
      const float w = half_width(r, t, cell, options.beam_increment);
      for (float s = -w; s <= w; s += cell) mark(c + s * across, kShadow);
      mark(c + w * across, kShadow);
    }
  }

  // 2. The direct evidence inside the shadow's box.
  if (direct != nullptr) {
    // A beam's free space ends the measurement noise in front of its reported point.
    const float noise = grid.options().noise;
    for (const SightLine& s : direct->free) {
      const Eigen::Vector2f d = s.to - s.from;
      const float length = d.norm();
      if (!(length > noise)) continue;
      const Eigen::Vector2f u = d / length;
      const auto part = clip(s.from, u, length - noise, box_lo, box_hi);
      if (!part) continue;
      for (float t = part->first; t <= part->second; t += step) mark(s.from + t * u, kDirectFree);
    }
    // A surface lies around its hits' centroid, within half a history cell: the grid cells that
    // box touches hold both sides of its zero crossing. No more: the phantom band a beam
    // through the mirror wrote just behind a real wall is no part of it (office-mirror: 5 to
    // 10 cm behind the east wall, inside the wall's history cell dilated by a grid cell).
    const float reach = 0.5f * direct->surface_cell_m;
    for (const Eigen::Vector2f& c : direct->surfaces) {
      if ((c.array() < box_lo.array() - reach).any() || (c.array() > box_hi.array() + reach).any())
        continue;
      const Eigen::Vector2f g0 = grid.to_grid(c - Eigen::Vector2f::Constant(reach));
      const Eigen::Vector2f g1 = grid.to_grid(c + Eigen::Vector2f::Constant(reach));
      for (int iy = floor_to_int(g0.y()); iy <= floor_to_int(g1.y()); ++iy)
        for (int ix = floor_to_int(g0.x()); ix <= floor_to_int(g1.x()); ++ix)
          mask.set(ix, iy, kDirectSurface);
    }
  }

  // 3. The erase.
  for (int iy = mask.y0(); iy <= mask.y1(); ++iy) {
    for (int ix = mask.x0(); ix <= mask.x1(); ++ix) {
      const std::uint8_t m = mask.at(ix, iy);
      if ((m & kShadow) == 0) continue;
      const TsdCell* c = grid.cell(ix, iy);
      if (c == nullptr || c->weight <= 0.0f) continue;
      ++count.shadow_cells;
      if ((m & kDirectSurface) != 0) {
        ++count.kept_surface;
      } else if ((m & kDirectFree) != 0) {
        if (c->tsd > 0.0f) {
          ++count.kept_free;
        } else {
          grid.mutable_cell(ix, iy)->tsd = 1.0f;  // a phantom surface where a beam saw free space
          ++count.freed;
        }
      } else {
        *grid.mutable_cell(ix, iy) = TsdCell{};
        ++count.erased;
      }
    }
  }
  return count;
}

}  // namespace refmap::slam
