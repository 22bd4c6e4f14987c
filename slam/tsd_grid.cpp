#include "slam/tsd_grid.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace refmap::slam {

namespace {

// Running weighted mean of Algorithm 6, lines 14-15, with the weight capped so that new
// evidence keeps a share of at least 1 / max_weight (the map stays dynamic).
inline void fuse(TsdCell& c, float tsd, float w, float max_weight) {
  const float sum = c.weight + w;
  c.tsd = (c.tsd * c.weight + tsd * w) / sum;
  c.weight = std::min(sum, max_weight);
}

}  // namespace

TsdGrid::TsdGrid(const TsdGridOptions& options)
    : options_(options),
      side_(1 << options.size_exp),
      tile_side_(1 << options.tile_exp),
      tiles_per_side_(1 << (options.size_exp - options.tile_exp)),
      tile_mask_((1 << options.tile_exp) - 1),
      cell_size_(options.cell_size),
      inv_cell_(1.0f / options.cell_size),
      rho_(static_cast<float>(options.truncation_cells) * options.cell_size),
      sigma_(0.0f),
      origin_(options.origin),
      tiles_(static_cast<std::size_t>(tiles_per_side_) *
             static_cast<std::size_t>(tiles_per_side_)) {
  if (!std::isfinite(origin_.x()) || !std::isfinite(origin_.y())) {
    origin_ = Eigen::Vector2f::Constant(-0.5f * static_cast<float>(side_) * cell_size_);
  }
  // Eq. 4.34 decays from 1 at -noise to 0.01 at -rho (the thesis gives no sigma).
  const float band = rho_ - options.noise;
  if (band > 0.0f) sigma_ = std::log(100.0f) / (band * band);
}

TsdGrid::TsdGrid(const TsdGrid& other)
    : options_(other.options_),
      side_(other.side_),
      tile_side_(other.tile_side_),
      tiles_per_side_(other.tiles_per_side_),
      tile_mask_(other.tile_mask_),
      cell_size_(other.cell_size_),
      inv_cell_(other.inv_cell_),
      rho_(other.rho_),
      sigma_(other.sigma_),
      origin_(other.origin_),
      tiles_(other.tiles_.size()),
      allocated_(other.allocated_) {
  const auto cells = static_cast<std::size_t>(tile_side_ * tile_side_);
  for (std::size_t i = 0; i < tiles_.size(); ++i) {
    if (!other.tiles_[i]) continue;
    tiles_[i] = std::make_unique<TsdCell[]>(cells);
    std::copy_n(other.tiles_[i].get(), cells, tiles_[i].get());
  }
}

TsdGrid& TsdGrid::operator=(const TsdGrid& other) {
  if (this != &other) *this = TsdGrid(other);
  return *this;
}

TsdCell* TsdGrid::mutable_tile(int tx, int ty) {
  if (tx < 0 || ty < 0 || tx >= tiles_per_side_ || ty >= tiles_per_side_) return nullptr;
  return mutable_cell(tx << options_.tile_exp, ty << options_.tile_exp);
}

TsdCell* TsdGrid::mutable_cell(int ix, int iy) {
  if (!inside(ix, iy)) return nullptr;
  auto& tile = tiles_[static_cast<std::size_t>((iy >> options_.tile_exp) * tiles_per_side_ +
                                               (ix >> options_.tile_exp))];
  if (!tile) {
    tile = std::make_unique<TsdCell[]>(static_cast<std::size_t>(tile_side_ * tile_side_));
    ++allocated_;
  }
  return &tile[static_cast<std::size_t>(((iy & tile_mask_) << options_.tile_exp) +
                                        (ix & tile_mask_))];
}

void TsdGrid::push(std::span<const Eigen::Vector2f> points, const Pose2& world_from_sensor,
                   float beam_increment) {
  const Eigen::Vector2f o = world_from_sensor * Eigen::Vector2f::Zero();
  const float c = static_cast<float>(std::cos(world_from_sensor.yaw));
  const float s = static_cast<float>(std::sin(world_from_sensor.yaw));
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2f& p = points[i];
    const float range = p.norm();
    if (!(range > 1e-3f)) continue;
    const Eigen::Vector2f dir_s = p / range;
    // Incidence from the neighbouring end points (sensor frame): |sin(tangent, beam)|.
    const float gap = std::max(0.1f, 0.05f * range);
    const bool has_prev = i > 0 && (points[i - 1] - p).norm() < gap;
    const bool has_next = i + 1 < n && (points[i + 1] - p).norm() < gap;
    float incidence = options_.min_incidence_weight;
    if (has_prev || has_next) {
      const Eigen::Vector2f t = (has_next ? points[i + 1] : p) - (has_prev ? points[i - 1] : p);
      const float len = t.norm();
      if (len > 1e-6f) {
        const float cross = std::abs(t.x() * dir_s.y() - t.y() * dir_s.x()) / len;
        incidence = std::max(cross, options_.min_incidence_weight);
      }
    }
    const float w_meas = incidence / (1.0f + range / options_.range_weight_scale);
    const Eigen::Vector2f dir(c * dir_s.x() - s * dir_s.y(), s * dir_s.x() + c * dir_s.y());
    // Near the sensor neighbouring beams cross the same cells: beam i carves free space only
    // from the range where beams with as many trailing zero bits in their index are about
    // `spacing` cells apart, spacing * cell / (increment * 2^(tz + 1)).
    float t_from = 0.0f;
    if (beam_increment > 0.0f && i > 0) {
      const int tz = std::min(std::countr_zero(static_cast<unsigned>(i)), 12);
      t_from = options_.free_space_spacing_cells * cell_size_ /
               (beam_increment * static_cast<float>(2 << tz));
    }
    integrate_beam(o, dir, range, w_meas, std::min(t_from, range - rho_ - cell_size_));
    // Sub-rays across the beam's angular cell, band only: spacing on the surface is
    // range * increment / cos(incidence).
    const float footprint = range * beam_increment / std::max(incidence, 0.3f);
    const int k = std::min(8, static_cast<int>(std::ceil(footprint / cell_size_)));
    for (int j = 0; j < k && k > 1; ++j) {
      const float da =
          beam_increment * ((static_cast<float>(j) + 0.5f) / static_cast<float>(k) - 0.5f);
      const float cj = std::cos(da), sj = std::sin(da);
      const Eigen::Vector2f dj(cj * dir.x() - sj * dir.y(), sj * dir.x() + cj * dir.y());
      integrate_beam(o, dj, range, w_meas, range - rho_ - cell_size_);
    }
  }
}

// One beam from o (world, m) along unit dir with measured range, from t_from (m) on: samples the
// ray every cell, each cell at most once in a row.
void TsdGrid::integrate_beam(const Eigen::Vector2f& o, const Eigen::Vector2f& dir, float range,
                             float w_meas, float t_from) {
  const Eigen::Vector2f g0 = to_grid(o);
  const float max_w = options_.max_weight;
  const float t_end = range + rho_;                // m: deepest cell behind the surface
  const float t_free = range - rho_ - cell_size_;  // m: before this, d > rho for sure
  const int steps = static_cast<int>(t_end * inv_cell_) + 1;
  int last_x = -1, last_y = -1;
  int cached_tile = -1;
  TsdCell* tile = nullptr;
  for (int k = std::max(0, static_cast<int>(t_from * inv_cell_)); k < steps; ++k) {
    const float t = (static_cast<float>(k) + 0.5f) * cell_size_;
    const float gx = g0.x() + t * inv_cell_ * dir.x();
    const float gy = g0.y() + t * inv_cell_ * dir.y();
    const int ix = floor_to_int((gx));
    const int iy = floor_to_int((gy));
    if (ix == last_x && iy == last_y) continue;
    last_x = ix;
    last_y = iy;
    if (!inside(ix, iy)) continue;
    const int tile_index = (iy >> options_.tile_exp) * tiles_per_side_ + (ix >> options_.tile_exp);
    if (tile_index != cached_tile) {
      cached_tile = tile_index;
      tile = mutable_cell(ix, iy) - (((iy & tile_mask_) << options_.tile_exp) + (ix & tile_mask_));
    }
    TsdCell& cell = tile[((iy & tile_mask_) << options_.tile_exp) + (ix & tile_mask_)];
    if (t < t_free) {  // free space in front of the surface
      if (cell.tsd < 1.0f || cell.weight < max_w) fuse(cell, 1.0f, w_meas, max_w);
      continue;
    }
    const Eigen::Vector2f centre = cell_centre(ix, iy);
    const float d = range - (centre - o).norm();  // eq. 4.33
    if (d < -rho_) continue;
    // Behind the surface the band only assumes the object is at least rho thick; a wall seen
    // from both sides is thinner. Space seen as free with the weight of about one square-on
    // observation keeps it; a few grazing beams' free space does not (on the sparse Intel log
    // it reached behind surfaces and cost their bands: 372 rejected registrations).
    if (d < -options_.noise && options_.keep_free_behind_surface &&
        cell.weight >= 1.0f && cell.tsd > 0.0f) continue;
    const float f =
        d >= -options_.noise
            ? 1.0f
            : std::exp(-sigma_ * (d + options_.noise) * (d + options_.noise));  // eq. 4.34
    // The tail of the band carries almost no weight; in a cell no beam has seen it would be
    // knowledge from an assumption (beside an object's edge: a surface that is not there).
    if (f < options_.behind_tail_min_factor && cell.weight <= 0.0f) continue;
    fuse(cell, std::min(d / rho_, 1.0f), w_meas * f, max_w);
  }
}

std::optional<float> TsdGrid::interpolate(const Eigen::Vector2f& world) const {
  const Eigen::Vector2f g = to_grid(world) - Eigen::Vector2f::Constant(0.5f);
  const int x0 = floor_to_int((g.x()));
  const int y0 = floor_to_int((g.y()));
  const float fx = g.x() - static_cast<float>(x0);
  const float fy = g.y() - static_cast<float>(y0);
  const TsdCell* c00 = cell(x0, y0);
  const TsdCell* c10 = cell(x0 + 1, y0);
  const TsdCell* c01 = cell(x0, y0 + 1);
  const TsdCell* c11 = cell(x0 + 1, y0 + 1);
  if (!c00 || !c10 || !c01 || !c11) return std::nullopt;
  if (c00->weight <= 0.0f || c10->weight <= 0.0f || c01->weight <= 0.0f || c11->weight <= 0.0f) {
    return std::nullopt;
  }
  const float a = c00->tsd + fx * (c10->tsd - c00->tsd);
  const float b = c01->tsd + fx * (c11->tsd - c01->tsd);
  return a + fy * (b - a);
}

std::optional<Eigen::Vector2f> TsdGrid::normal(const Eigen::Vector2f& world) const {
  const Eigen::Vector2f dx(cell_size_, 0.0f), dy(0.0f, cell_size_);
  const auto xp = interpolate(world + dx), xm = interpolate(world - dx);
  const auto yp = interpolate(world + dy), ym = interpolate(world - dy);
  if (!xp || !xm || !yp || !ym) return std::nullopt;
  const Eigen::Vector2f g(*xp - *xm, *yp - *ym);
  const float len = g.norm();
  if (len < 1e-6f) return std::nullopt;
  return g / len;
}

CellBox TsdGrid::known_bounds() const {
  CellBox box{side_, side_, -1, -1};
  for (int ty = 0; ty < tiles_per_side_; ++ty) {
    for (int tx = 0; tx < tiles_per_side_; ++tx) {
      const auto& tile = tiles_[static_cast<std::size_t>(ty * tiles_per_side_ + tx)];
      if (!tile) continue;
      for (int ly = 0; ly < tile_side_; ++ly) {
        for (int lx = 0; lx < tile_side_; ++lx) {
          if (tile[static_cast<std::size_t>(ly * tile_side_ + lx)].weight <= 0.0f) continue;
          const int ix = tx * tile_side_ + lx, iy = ty * tile_side_ + ly;
          box.min_x = std::min(box.min_x, ix);
          box.min_y = std::min(box.min_y, iy);
          box.max_x = std::max(box.max_x, ix);
          box.max_y = std::max(box.max_y, iy);
        }
      }
    }
  }
  return box;
}

}  // namespace refmap::slam
