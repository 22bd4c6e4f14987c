// Scan-to-model registration (thesis Algorithm 3, line 4): point-to-line ICP against the
// raycast model with a Geman-McClure kernel, stopped when the update is tiny; when the fit
// from the prediction is poor (or always, for sparse logs) a branch-and-bound correlative
// search over the TSD grid (scan-to-map) proposes a start pose, ICP refines it, and the better
// of the two ICP runs wins (inlier fraction less the search's motion prior).
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>
#include <span>
#include <vector>

#include "slam/correlative_search.hpp"
#include "slam/model_index.hpp"
#include "slam/pose2.hpp"
#include "slam/raycast.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

enum class CoarseSearchMode { kNever, kOnPoorFit, kAlways };

struct IcpOptions {
  int max_iterations = 80;          // appendix A: icp_iterations
  float max_correspondence = 0.3f;  // m: nearest model point gate
  float kernel_start = 0.15f;       // m: Geman-McClure scale at the first iteration ...
  float kernel_min = 0.03f;         // m: ... shrinking by kernel_decay per iteration to this
  float kernel_decay = 0.8f;
  float inlier_distance = 0.05f;        // m: |point-to-line residual| counted as an inlier
  float converged_translation = 1e-4f;  // m: stop when an update is smaller than this ...
  float converged_rotation = 1e-4f;     // rad: ... and this, at the final kernel scale
  // Degenerate directions (a corridor along its axis): an eigenvector of the normal equations
  // (yaw scaled by the scan's RMS range, so that metres and radians compare) whose eigenvalue
  // is below weak_ratio times the largest is held at the motion prior (the prediction), so
  // the registration keeps the predicted motion there instead of sliding. 0: off; [0, 1).
  float weak_ratio = 0.0f;
};

struct RegistrationOptions {
  IcpOptions icp;
  CorrelativeSearchOptions search;
  CoarseSearchMode coarse = CoarseSearchMode::kOnPoorFit;
  float good_fit = 0.6f;              // inlier fraction above which the ICP from the prediction
                                      // is taken without a coarse search (kOnPoorFit)
  float min_inlier_fraction = 0.25f;  // residual check: below this, the match is rejected
  int min_correspondences = 20;
  // Among the ICP runs (from the prediction, from the coarse pose) the fit score is
  // inlier_fraction less the search's motion prior: equal fits go to the nearer pose.
  // Runs from the prediction and from the coarse pose closer than this reached the same pose.
  float same_translation = 0.05f;  // m
  float same_rotation = 0.02f;     // rad
};

struct RegistrationResult {
  Pose2 pose;              // world <- sensor
  Pose2 start;             // world <- sensor: where the chosen ICP run started (prediction or
                           // coarse-search pose); the plausibility limits apply to start -> pose
  bool valid = false;      // passed the residual checks
  bool converged = false;  // the last update was below the thresholds
  bool coarse_used = false;
  float coarse_score = 0.0f;  // mean coarse-search score of the start, when coarse_used
  int iterations = 0;         // ICP iterations of the chosen run (all runs: total_iterations)
  int total_iterations = 0;
  int correspondences = 0;
  float inlier_fraction = 0.0f;  // inliers / scan points
  float rms = 0.0f;              // m: point-to-line residual RMS over the inliers
  // Projector onto the directions held at the prior in the last iteration (zero when none),
  // in yaw-scaled pose units (x m, y m, yaw * weak_length m).
  Eigen::Matrix3d weak = Eigen::Matrix3d::Zero();
  double weak_length = 1.0;  // m
};

class Registration {
 public:
  explicit Registration(const RegistrationOptions& options = {});

  // Aligns scan points (sensor frame) to the model (world frame) starting at `prediction`.
  RegistrationResult align(std::span<const Eigen::Vector2f> points, const Model& model,
                           const TsdGrid& grid, const Pose2& prediction);

  // One ICP run from `start` against the model indexed by the last align() or index();
  // degenerate directions are held at `prior` (IcpOptions::weak_ratio).
  RegistrationResult icp(std::span<const Eigen::Vector2f> points, const Model& model,
                         const Pose2& start, const Pose2& prior) const;
  RegistrationResult icp(std::span<const Eigen::Vector2f> points, const Model& model,
                         const Pose2& start) const {
    return icp(points, model, start, start);
  }
  void index(const Model& model) { index_.build(model.points); }

  const RegistrationOptions& options() const { return options_; }

 private:
  RegistrationOptions options_;
  ModelIndex index_;
  CorrelativeSearch search_;
};

}  // namespace refmap::slam
