// Coarse search for large motions before ICP: a multi-resolution correlative scan matcher
// (Olson 2009, "Real-time correlative scan matching"; branch and bound over max-pooled grids as
// in Hess et al. 2016, "Real-time loop closure in 2D LIDAR SLAM", section V). It finds the pose
// in a window around a prediction that maximises the mean score of the scan points on a field
// of the TSD grid, score max(0, 1 - |d| / field_width) with d = tsd * rho (a tent around every
// surface, 0 in free or unknown space). The search is exact on its lattice (translation step =
// match cell, rotation step `step_rotation`); ICP refines the result.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "slam/pose2.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

struct CorrelativeSearchOptions {
  float window_translation = 1.5f;  // m, each axis, around the prediction
  float window_rotation = 0.785f;   // rad (45 deg), around the prediction
  float resolution = 0.05f;         // m: match cell, a whole number of TSD cells (rounded)
  float step_rotation = 0.0087f;    // rad (0.5 deg)
  float max_range = 15.0f;          // m: farther points are not used (bounds the field)
  int max_points = 180;             // scan points used (every k-th)
  int levels = 7;                   // the finest grid and 6 max-pooled ones (2^6 cells wide)
  float field_width = 0.25f;        // m: the score falls to 0 this far from a surface (<= rho;
                                    // narrower tents, 0.10-0.15 m, lost the Intel log)
  float min_score = 0.05f;          // mean score below which nothing is found
  // Score of a point in known free space (a cell every beam passed through, tsd above
  // free_tsd): negative information. A young map (one or two scans of a corridor) scores the
  // surfaces alike all along the corridor; only the free space the earlier scans saw tells
  // where the corridor's openings and ends are not. 0: free space scores like unknown space.
  float free_score = 0.0f;  // [-1, 0]
  float free_tsd = 0.999f;
  // Motion prior subtracted from the mean score: prior_translation * dt^2 (m) +
  // prior_rotation * dyaw^2 (rad) from the prediction; among near-equal matches (a corridor, a
  // symmetric room) the one nearer the prediction wins.
  float prior_translation = 0.03f;  // 1 / m^2
  float prior_rotation = 0.12f;     // 1 / rad^2
  // Weight every point's score by its range over the used points' mean range (the surface
  // length its beam spans, as IcpOptions::range_weight): a distant corridor end seen by a few
  // beams counts for its length, not for its few points. The mean score stays in [0, 1].
  bool range_weight = false;
};

struct SearchCandidate {
  Pose2 pose;          // world <- sensor
  float score = 0.0f;  // mean over the used points, [0, 1]
  bool found = false;
};

class CorrelativeSearch {
 public:
  explicit CorrelativeSearch(const CorrelativeSearchOptions& options = {});

  // The best pose of the window around `prediction` (points in the sensor frame).
  SearchCandidate search(const TsdGrid& grid, std::span<const Eigen::Vector2f> points,
                         const Pose2& prediction);
  // A window other than the configured one (the wide search after a failure): half-widths in
  // m and rad; the motion prior is scaled so that it costs the same at the window's edge.
  void set_window(float translation, float rotation);
  const CorrelativeSearchOptions& options() const { return options_; }

 private:
  struct Node {
    int rotation, x, y;  // rotation index, cell offset of the node's corner
    float score;         // sum over the points (an upper bound above level 0)
  };

  void build_field(const TsdGrid& grid, const Eigen::Vector2f& corner_cells, float cells_wide);
  float score(int level, const Node& n) const;  // prior included
  float prior(int level, const Node& n) const;
  Node descend(std::vector<Node>& nodes, int level, float floor);

  CorrelativeSearchOptions options_;
  CorrelativeSearchOptions configured_;  // set_window() scales from these
  // levels_[h][y * nx_ + x]: max of the finest field over cells [x, x + 2^h) x [y, y + 2^h).
  std::vector<std::vector<float>> levels_;
  int nx_ = 0, ny_ = 0;
  int window_cells_ = 0;  // translation offsets -w .. w cells
  int points_per_rotation_ = 0;
  int rotations_ = 0;  // rotation indices 0 .. 2 * rotations_, the prediction's at rotations_
  float res_ = 0.05f;  // m: match cell of the current search
  std::vector<Eigen::Array2i> cells_;  // per rotation, the points' cells at offset 0
  std::vector<float> weights_;         // per used point (the same for every rotation), mean 1
};

}  // namespace refmap::slam
