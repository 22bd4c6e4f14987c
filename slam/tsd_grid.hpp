// Truncated signed distance grid of TSD-SLAM (thesis section 4.4, Algorithms 4 and 6).
// A square of 2^size_exp cells a side, stored as square partitions (tiles) that are allocated the
// first time a measurement touches them. Values are normalised: +1 free, 0 at a surface, -1 at
// the truncation radius behind it; a cell with weight 0 is unknown.
#pragma once

#include <Eigen/Core>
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
  int size_exp = 11;          // map side 2^size_exp cells (appendix A: map_size 11)
  int tile_exp = 5;           // partitions of 2^tile_exp = 32 cells a side
  float cell_size = 0.025f;   // m: appendix A allows 0.015 or 0.025; 2.5 cm so 2^11 cells span
                              // 51.2 m (1.5 cm: 30.7 m, less than one floor of the Intel lab)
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
  // World position of the corner of cell (0, 0); NaN centres the map on the world origin.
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

  // Cell access; nullptr outside the map or in a partition never touched.
  const TsdCell* cell(int ix, int iy) const {
    if (!inside(ix, iy)) return nullptr;
    const TsdCell* tile =
        tiles_[static_cast<std::size_t>((iy >> options_.tile_exp) * tiles_per_side_ +
                                        (ix >> options_.tile_exp))]
            .get();
    if (tile == nullptr) return nullptr;
    return &tile[((iy & tile_mask_) << options_.tile_exp) + (ix & tile_mask_)];
  }
  TsdCell* mutable_cell(int ix, int iy);  // allocates the partition; nullptr outside the map
  bool inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < side_ && iy < side_; }

  // Continuous cell coordinates of a world point (cell (i, j) spans [i, i+1) x [j, j+1)).
  Eigen::Vector2f to_grid(const Eigen::Vector2f& world) const {
    return (world - origin_) * inv_cell_;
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

  int side() const { return side_; }
  int tile_side() const { return tile_side_; }
  float cell_size() const { return cell_size_; }
  float truncation() const { return rho_; }  // m
  const Eigen::Vector2f& origin() const { return origin_; }
  const TsdGridOptions& options() const { return options_; }
  std::size_t allocated_tiles() const { return allocated_; }

  // Partitions by tile index (tx, ty in [0, tiles_per_side)), tile_side^2 cells row-major:
  // for serialisation. tile() is nullptr for a partition never touched; mutable_tile()
  // allocates it.
  int tiles_per_side() const { return tiles_per_side_; }
  const TsdCell* tile(int tx, int ty) const {
    return tiles_[static_cast<std::size_t>(ty * tiles_per_side_ + tx)].get();
  }
  TsdCell* mutable_tile(int tx, int ty);

 private:
  void integrate_beam(const Eigen::Vector2f& o, const Eigen::Vector2f& dir, float range,
                      float w_meas, float t_from);

  TsdGridOptions options_;
  int side_;
  int tile_side_;
  int tiles_per_side_;
  int tile_mask_;
  float cell_size_;
  float inv_cell_;
  float rho_;
  float sigma_;  // decay of eq. 4.34 behind the surface
  Eigen::Vector2f origin_;
  std::vector<std::unique_ptr<TsdCell[]>> tiles_;
  std::size_t allocated_ = 0;
};

}  // namespace refmap::slam
