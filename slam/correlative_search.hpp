// Coarse search for large motions before ICP: scores a window of poses around a prediction
// by how close the rotated and shifted scan points fall to surfaces of the TSD grid
// (score 1 - |tsd| of the point's cell, 0 where unknown), an exhaustive correlative search
// in the spirit of Olson (2009) on the TSD band instead of a likelihood field.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>
#include <vector>

#include "slam/pose2.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

struct CorrelativeSearchOptions {
  float window_translation = 1.2f;  // m, each axis, around the prediction
  float window_rotation = 0.7f;     // rad (40 deg), around the prediction
  float step_translation = 0.10f;   // m
  float step_rotation = 0.035f;     // rad (2 deg)
  int max_points = 120;             // scan points used (every k-th)
  // Score penalty tie_break * (dt^2 / 1 m^2 + dyaw^2 / 0.25 rad^2): among equal matches (a
  // corridor) the one nearer the prediction wins.
  float tie_break = 0.03f;
};

struct SearchCandidate {
  Pose2 pose;          // world <- sensor
  float score = 0.0f;  // mean over the used points, [0, 1]
};

class CorrelativeSearch {
 public:
  static constexpr int kCandidates = 4;

  explicit CorrelativeSearch(const CorrelativeSearchOptions& options = {});

  // The best poses, best first, mutually apart by more than a step; unused entries score 0.
  std::array<SearchCandidate, kCandidates> search(const TsdGrid& grid,
                                                  std::span<const Eigen::Vector2f> points,
                                                  const Pose2& prediction);

 private:
  CorrelativeSearchOptions options_;
  std::vector<Eigen::Vector2f> rotated_;  // grid coordinates of the points for one rotation
};

}  // namespace refmap::slam
