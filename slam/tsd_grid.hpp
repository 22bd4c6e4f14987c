// Truncated signed distance grid of TSD-SLAM (thesis section 4.4, Algorithms 4 and 6).
// The plane in square partitions (tiles) of 2^tile_exp cells a side, allocated the first time a
// measurement touches them, anywhere: cell indices are signed. Tiles are found through blocks
// of 32 x 32 tile pointers (25.6 m at the defaults), themselves allocated on first touch, in a
// block table that grows in any direction as the robot goes: memory follows the area seen
// (8 KiB a tile, 8 KiB a block, 8 bytes per block of the explored bounding box), no edge.
// Values are normalised: +1 free, 0 at a surface, -1 at the truncation radius behind it; a cell
// with weight 0 is unknown. An optional memory cap refuses new tiles; every cell update it
// refuses is counted (refused_cells()), nothing is dropped silently.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "slam/pose2.hpp"

namespace refmap::slam {

// floor() for the hot loops (std::floor is a library call on baseline x86-64).
inline int floor_to_int(float v) {
  const int i = static_cast<int>(v);
  return i - (v < static_cast<float>(i) ? 1 : 0);
}

struct TsdGridOptions {
  // Initial extent, 2^size_exp cells a side centred on the origin (appendix A: map_size 11):
  // the tile table first reserved and, with a NaN origin, where cell (0, 0) lies. Not a limit.
  int size_exp = 11;
  int tile_exp = 5;           // partitions of 2^tile_exp = 32 cells a side
  float cell_size = 0.025f;   // m: appendix A allows 0.015 or 0.025
  int truncation_cells = 10;  // truncation radius rho in cells (appendix A: 10)
  float noise = 0.05f;        // m: epsilon_noise of eq. 4.34 (appendix A: zrand 0.05 m)
  float max_weight = 20.0f;   // cap of the accumulated weight: bounded memory, dynamic map
  float range_weight_scale = 10.0f;    // m: weight 1 / (1 + range / scale)
  float min_incidence_weight = 0.15f;  // floor of the cos(incidence) factor
  // Free space is carved by a subset of beams spaced about this many cells apart at each
  // range (neighbouring beams overlap near the sensor); later scans fill the gaps.
  float free_space_spacing_cells = 2.0f;
  // The band behind a measured surface (more than `noise` behind it) is written only into cells
  // not already known as free with a weight of at least 1 (about one square-on observation):
  // walls thinner than rho seen from both sides keep both faces.
  bool keep_free_behind_surface = true;
  // Behind the surface a cell never seen before is written only where eq. 4.34's weight factor
  // is at least this, [0, 1] (0.3: down to 13 cm behind; 0: the whole band to rho). The band
  // of a beam that hits an object near its edge at an angle reaches past the edge.
  float behind_tail_min_factor = 0.3f;
  // Memory cap of tiles plus tile table, bytes; 0: unlimited. Beyond it no tile is allocated.
  std::size_t max_bytes = 0;
  // World position of the corner of cell (0, 0); NaN centres the initial extent on the origin.
  Eigen::Vector2f origin{std::numeric_limits<float>::quiet_NaN(),
                         std::numeric_limits<float>::quiet_NaN()};
};

struct TsdCell {
  float tsd = 1.0f;     // normalised truncated signed distance, [-1, 1]
  float weight = 0.0f;  // 0: unknown
};

// Axis-aligned box of cell indices, inclusive; empty when min > max.
struct CellBox {
  int min_x = 0, min_y = 0, max_x = -1, max_y = -1;
  bool empty() const { return min_x > max_x || min_y > max_y; }
};

class TsdGrid {
 public:
  explicit TsdGrid(const TsdGridOptions& options = {});
  // Deep copies (checkpoints, snapshots); moves are cheap.
  TsdGrid(const TsdGrid& other);
  TsdGrid& operator=(const TsdGrid& other);
  TsdGrid(TsdGrid&&) noexcept = default;
  TsdGrid& operator=(TsdGrid&&) noexcept = default;

  // Algorithm 6 (PUSH), by walking each beam: cells within rho of the end point get
  // min(d / rho, 1) with d = range - |sensor - cell| (eq. 4.33), weighted by eq. 4.34 times a
  // range and incidence factor; cells further in front get +1 (free space), so objects that
  // moved fade out. `points` are end points in the sensor frame, in beam order.
  // `beam_increment` (rad) is the scanner's angular step: where neighbouring beams are more than
  // a cell apart on the surface, the band is also written along sub-rays that fill the gap
  // (each cell then takes its nearest beam's range, as Algorithm 6's back-projection does).
  void push(std::span<const Eigen::Vector2f> points, const Pose2& world_from_sensor,
            float beam_increment = 0.0f);

  // Cell access; nullptr in a partition never touched. Allocation-free.
  const TsdCell* cell(int ix, int iy) const {
    const TsdCell* t = tile(ix >> tile_exp_, iy >> tile_exp_);
    if (t == nullptr) return nullptr;
    return &t[((iy & tile_mask_) << tile_exp_) + (ix & tile_mask_)];
  }
  // Allocates the partition (growing the tile table if needed); nullptr only where the memory
  // cap or the index range (|index| < 2^29 cells) refuses it, counted in refused_cells().
  TsdCell* mutable_cell(int ix, int iy);

  // Continuous cell coordinates of a world point (cell (i, j) spans [i, i+1) x [j, j+1)).
  Eigen::Vector2f to_grid(const Eigen::Vector2f& world) const {
    return (world - origin_) * inv_cell_;
  }
  // The cell holding a world point; nullptr in a partition never touched.
  const TsdCell* cell_at(const Eigen::Vector2f& world) const {
    const Eigen::Vector2f g = to_grid(world);
    return cell(floor_to_int(g.x()), floor_to_int(g.y()));
  }
  Eigen::Vector2f cell_centre(int ix, int iy) const {
    return origin_ + Eigen::Vector2f(ix + 0.5f, iy + 0.5f) * cell_size_;
  }

  // Bilinear value at a world point when the four nearest cells are known.
  std::optional<float> interpolate(const Eigen::Vector2f& world) const;
  // Unit gradient (towards free space) by central differences of the bilinear field.
  std::optional<Eigen::Vector2f> normal(const Eigen::Vector2f& world) const;

  // Bounding box of the known cells (weight > 0); scans the allocated partitions.
  CellBox known_bounds() const;
  // Bounding box of the allocated partitions, in cells (O(1)): what any cell read can find.
  CellBox allocated_bounds() const;
  // allocated_bounds() in world metres, {x_min, y_min, x_max, y_max}; nullopt while empty.
  std::optional<std::array<float, 4>> explored_extent_m() const;

  int tile_exp() const { return tile_exp_; }
  int tile_side() const { return tile_side_; }
  // Partition coordinate of a cell index (floor division, also for negative indices).
  int tile_of(int cell_index) const { return cell_index >> tile_exp_; }
  float cell_size() const { return cell_size_; }
  float truncation() const { return rho_; }  // m
  const Eigen::Vector2f& origin() const { return origin_; }
  const TsdGridOptions& options() const { return options_; }
  std::size_t allocated_tiles() const { return allocated_; }
  // Tiles plus the tile table, bytes: what max_bytes caps.
  std::size_t memory_bytes() const;
  // Cell updates refused by the memory cap or the index range since construction.
  std::uint64_t refused_cells() const { return refused_; }

  // Partitions by signed tile coordinates (cells [t * tile_side, (t + 1) * tile_side)),
  // tile_side^2 cells row-major: for serialisation. tile() is nullptr for a partition never
  // touched; mutable_tile() allocates it (nullptr where refused, as mutable_cell()).
  const TsdCell* tile(int tx, int ty) const {
    const auto bx = static_cast<unsigned>((tx >> kBlockExp) - block_x0_);
    const auto by = static_cast<unsigned>((ty >> kBlockExp) - block_y0_);
    if (bx >= blocks_w_ || by >= blocks_h_) return nullptr;
    const Block* b = blocks_[by * blocks_w_ + bx].get();
    if (b == nullptr) return nullptr;
    return (*b)[static_cast<std::size_t>(((ty & kBlockMask) << kBlockExp) + (tx & kBlockMask))]
        .get();
  }
  TsdCell* mutable_tile(int tx, int ty);
  // Grows the block table once to hold tiles [tx0, tx1] x [ty0, ty1] (a decoder knowing what
  // comes); false where the cap or the index range refuses it.
  bool reserve_tiles(int tx0, int ty0, int tx1, int ty1);
  // Every allocated partition in ascending (ty, tx) order: f(tx, ty, const TsdCell* cells).
  template <typename F>
  void for_each_tile(F&& f) const {
    for (unsigned by = 0; by < blocks_h_; ++by) {
      for (int ly = 0; ly < kBlockSide; ++ly) {
        for (unsigned bx = 0; bx < blocks_w_; ++bx) {
          const Block* b = blocks_[by * blocks_w_ + bx].get();
          if (b == nullptr) continue;
          for (int lx = 0; lx < kBlockSide; ++lx) {
            const TsdCell* t = (*b)[static_cast<std::size_t>((ly << kBlockExp) + lx)].get();
            if (t == nullptr) continue;
            f(((block_x0_ + static_cast<int>(bx)) << kBlockExp) + lx,
              ((block_y0_ + static_cast<int>(by)) << kBlockExp) + ly, t);
          }
        }
      }
    }
  }

 private:
  static constexpr int kBlockExp = 5;  // a block: 2^5 x 2^5 tile pointers
  static constexpr int kBlockSide = 1 << kBlockExp;
  static constexpr int kBlockMask = kBlockSide - 1;
  using Block = std::array<std::unique_ptr<TsdCell[]>, kBlockSide * kBlockSide>;

  void integrate_beam(const Eigen::Vector2f& o, const Eigen::Vector2f& dir, float range,
                      float w_meas, float t_from);

  bool grow_to(int tx0, int ty0, int tx1, int ty1);
  TsdCell* allocate_tile(std::unique_ptr<TsdCell[]>& slot, int tx, int ty);

  TsdGridOptions options_;
  int tile_exp_;
  int tile_side_;
  int tile_mask_;
  float cell_size_;
  float inv_cell_;
  float rho_;
  float sigma_;  // decay of eq. 4.34 behind the surface
  Eigen::Vector2f origin_;
  // The block table: blocks [block_x0_, + blocks_w_) x [block_y0_, + blocks_h_), row-major.
  int block_x0_ = 0, block_y0_ = 0;
  unsigned blocks_w_ = 0, blocks_h_ = 0;
  std::vector<std::unique_ptr<Block>> blocks_;
  std::size_t allocated_ = 0, allocated_blocks_ = 0;
  CellBox allocated_tile_box_{0, 0, -1, -1};  // in tile coordinates
  std::uint64_t refused_ = 0;
};

}  // namespace refmap::slam
