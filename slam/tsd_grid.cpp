#include "slam/tsd_grid.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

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

// Cell indices stay within +-2^29 (13,000 km at 2.5 cm): tile arithmetic cannot overflow.
constexpr int kMaxCellIndex = 1 << 29;
// The block table stays below 2^22 entries (32 MiB, e.g. 52 km x 52 km at 25.6 m a block).
constexpr std::uint64_t kMaxTableBlocks = std::uint64_t{1} << 22;

TsdGrid::TsdGrid(const TsdGridOptions& options)
    : options_(options),
      tile_exp_(options.tile_exp),
      tile_side_(1 << options.tile_exp),
      tile_mask_((1 << options.tile_exp) - 1),
      cell_size_(options.cell_size),
      inv_cell_(1.0f / options.cell_size),
      rho_(static_cast<float>(options.truncation_cells) * options.cell_size),
      sigma_(0.0f),
      origin_(options.origin) {
  const int side = 1 << options.size_exp;
  if (!std::isfinite(origin_.x()) || !std::isfinite(origin_.y())) {
    origin_ = Eigen::Vector2f::Constant(-0.5f * static_cast<float>(side) * cell_size_);
  }
  // The initial extent's block table is only reserved: a cap smaller than it starts empty.
  const int n = std::max(1, side >> tile_exp_);
  grow_to(0, 0, n - 1, n - 1);
  // Eq. 4.34 decays from 1 at -noise to 0.01 at -rho (the thesis gives no sigma).
  const float band = rho_ - options.noise;
  if (band > 0.0f) sigma_ = std::log(100.0f) / (band * band);
}

TsdGrid::TsdGrid(const TsdGrid& other)
    : options_(other.options_),
      tile_exp_(other.tile_exp_),
      tile_side_(other.tile_side_),
      tile_mask_(other.tile_mask_),
      cell_size_(other.cell_size_),
      inv_cell_(other.inv_cell_),
      rho_(other.rho_),
      sigma_(other.sigma_),
      origin_(other.origin_),
      block_x0_(other.block_x0_),
      block_y0_(other.block_y0_),
      blocks_w_(other.blocks_w_),
      blocks_h_(other.blocks_h_),
      blocks_(other.blocks_.size()),
      allocated_(other.allocated_),
      allocated_blocks_(other.allocated_blocks_),
      allocated_tile_box_(other.allocated_tile_box_),
      refused_(other.refused_) {
  const auto cells = static_cast<std::size_t>(tile_side_ * tile_side_);
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (!other.blocks_[i]) continue;
    blocks_[i] = std::make_unique<Block>();
    for (std::size_t k = 0; k < blocks_[i]->size(); ++k) {
      const TsdCell* from = (*other.blocks_[i])[k].get();
      if (from == nullptr) continue;
      (*blocks_[i])[k] = std::make_unique<TsdCell[]>(cells);
      std::copy_n(from, cells, (*blocks_[i])[k].get());
    }
  }
}

TsdGrid& TsdGrid::operator=(const TsdGrid& other) {
  if (this != &other) *this = TsdGrid(other);
  return *this;
}

std::size_t TsdGrid::memory_bytes() const {
  return allocated_ * static_cast<std::size_t>(tile_side_ * tile_side_) * sizeof(TsdCell) +
         allocated_blocks_ * sizeof(Block) + blocks_.size() * sizeof(blocks_[0]);
}

// Rebuilds the block table to cover its old range and the tiles [tx0, tx1] x [ty0, ty1]; blocks
// and tiles do not move (cached tile pointers stay valid).
bool TsdGrid::grow_to(int tx0, int ty0, int tx1, int ty1) {
  const int limit = kMaxCellIndex >> tile_exp_;
  if (tx0 < -limit || ty0 < -limit || tx1 >= limit || ty1 >= limit) return false;
  int bx0 = tx0 >> kBlockExp, by0 = ty0 >> kBlockExp, bx1 = tx1 >> kBlockExp,
      by1 = ty1 >> kBlockExp;
  if (blocks_w_ > 0) {
    bx0 = std::min(bx0, block_x0_);
    by0 = std::min(by0, block_y0_);
    bx1 = std::max(bx1, block_x0_ + static_cast<int>(blocks_w_) - 1);
    by1 = std::max(by1, block_y0_ + static_cast<int>(blocks_h_) - 1);
  }
  const auto w = static_cast<std::uint64_t>(bx1 - bx0 + 1),
             h = static_cast<std::uint64_t>(by1 - by0 + 1);
  if (w * h == blocks_.size()) return true;
  if (w * h > kMaxTableBlocks) return false;
  if (options_.max_bytes > 0 &&
      memory_bytes() + (w * h - blocks_.size()) * sizeof(blocks_[0]) > options_.max_bytes) {
    return false;
  }
  std::vector<std::unique_ptr<Block>> table(static_cast<std::size_t>(w * h));
  for (unsigned y = 0; y < blocks_h_; ++y) {
    for (unsigned x = 0; x < blocks_w_; ++x) {
      const auto nx = static_cast<std::size_t>(block_x0_ + static_cast<int>(x) - bx0);
      const auto ny = static_cast<std::size_t>(block_y0_ + static_cast<int>(y) - by0);
      table[ny * w + nx] = std::move(blocks_[y * blocks_w_ + x]);
    }
  }
  blocks_ = std::move(table);
  block_x0_ = bx0;
  block_y0_ = by0;
  blocks_w_ = static_cast<unsigned>(w);
  blocks_h_ = static_cast<unsigned>(h);
  return true;
}

bool TsdGrid::reserve_tiles(int tx0, int ty0, int tx1, int ty1) {
  return grow_to(tx0, ty0, tx1, ty1);
}

TsdCell* TsdGrid::allocate_tile(std::unique_ptr<TsdCell[]>& slot, int tx, int ty) {
  const std::size_t bytes = static_cast<std::size_t>(tile_side_ * tile_side_) * sizeof(TsdCell);
  if (options_.max_bytes > 0 && memory_bytes() + bytes > options_.max_bytes) return nullptr;
  slot = std::make_unique<TsdCell[]>(static_cast<std::size_t>(tile_side_ * tile_side_));
  ++allocated_;
  CellBox& b = allocated_tile_box_;
  if (b.empty()) {
    b = {tx, ty, tx, ty};
  } else {
    b = {std::min(b.min_x, tx), std::min(b.min_y, ty), std::max(b.max_x, tx),
         std::max(b.max_y, ty)};
  }
  return slot.get();
}

TsdCell* TsdGrid::mutable_tile(int tx, int ty) {
  auto bx = static_cast<unsigned>((tx >> kBlockExp) - block_x0_);
  auto by = static_cast<unsigned>((ty >> kBlockExp) - block_y0_);
  if (bx >= blocks_w_ || by >= blocks_h_) {
    // Grow towards the new block by half the table again (amortised), else just to it.
    const int sx = (tx >> kBlockExp) - block_x0_, sy = (ty >> kBlockExp) - block_y0_;
    const int mx = std::max(2, static_cast<int>(blocks_w_ / 2)) * kBlockSide;
    const int my = std::max(2, static_cast<int>(blocks_h_ / 2)) * kBlockSide;
    const bool grown = grow_to(sx < 0 ? tx - mx : tx, sy < 0 ? ty - my : ty,
                               sx >= static_cast<int>(blocks_w_) ? tx + mx : tx,
                               sy >= static_cast<int>(blocks_h_) ? ty + my : ty) ||
                       grow_to(tx, ty, tx, ty);
    if (!grown) return nullptr;
    bx = static_cast<unsigned>((tx >> kBlockExp) - block_x0_);
    by = static_cast<unsigned>((ty >> kBlockExp) - block_y0_);
  }
  auto& block = blocks_[by * blocks_w_ + bx];
  if (!block) {
    if (options_.max_bytes > 0 && memory_bytes() + sizeof(Block) > options_.max_bytes)
      return nullptr;
    block = std::make_unique<Block>();
    ++allocated_blocks_;
  }
  auto& slot =
      (*block)[static_cast<std::size_t>(((ty & kBlockMask) << kBlockExp) + (tx & kBlockMask))];
  return slot ? slot.get() : allocate_tile(slot, tx, ty);
}

TsdCell* TsdGrid::mutable_cell(int ix, int iy) {
  TsdCell* tile = mutable_tile(ix >> tile_exp_, iy >> tile_exp_);
  if (tile == nullptr) {
    ++refused_;
    return nullptr;
  }
  return &tile[static_cast<std::size_t>(((iy & tile_mask_) << tile_exp_) + (ix & tile_mask_))];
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
  int last_x = std::numeric_limits<int>::min(), last_y = 0;
  int cached_tx = std::numeric_limits<int>::min(), cached_ty = 0;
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
    if (ix >> tile_exp_ != cached_tx || iy >> tile_exp_ != cached_ty) {
      cached_tx = ix >> tile_exp_;
      cached_ty = iy >> tile_exp_;
      tile = mutable_tile(cached_tx, cached_ty);
    }
    if (tile == nullptr) {  // refused by the memory cap: counted, never silently lost
      ++refused_;
      continue;
    }
    TsdCell& cell = tile[((iy & tile_mask_) << tile_exp_) + (ix & tile_mask_)];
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
  CellBox box{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
              std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
  for_each_tile([&](int tx, int ty, const TsdCell* tile) {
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
  });
  return box;
}

CellBox TsdGrid::allocated_bounds() const {
  const CellBox& t = allocated_tile_box_;
  if (t.empty()) return {};
  return {t.min_x * tile_side_, t.min_y * tile_side_, (t.max_x + 1) * tile_side_ - 1,
          (t.max_y + 1) * tile_side_ - 1};
}

std::optional<std::array<float, 4>> TsdGrid::explored_extent_m() const {
  const CellBox b = allocated_bounds();
  if (b.empty()) return std::nullopt;
  return std::array<float, 4>{origin_.x() + static_cast<float>(b.min_x) * cell_size_,
                              origin_.y() + static_cast<float>(b.min_y) * cell_size_,
                              origin_.x() + static_cast<float>(b.max_x + 1) * cell_size_,
                              origin_.y() + static_cast<float>(b.max_y + 1) * cell_size_};
}

}  // namespace refmap::slam
