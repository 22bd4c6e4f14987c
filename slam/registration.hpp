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
  // Degenerate constraint (a corridor seen from a young map): when the chosen run's weakest
  // stiffness (eigenvalue of the normal equations, yaw scaled by the scan's RMS range) is below
  // degenerate_ratio times the strongest, the scan does not tell where the pose lies along that
  // direction, and what the inlier count says there (the points that fall beyond the map's
  // known extent) is no evidence. ICP is run again with that direction held at the prediction;
  // its pose is taken when it passes the residual checks and puts at most
  // degenerate_conflict_margin more of the points into known free space (see conflict_weight)
  // than the free run: the data cannot choose, the motion prior does. 0: off; [0, 1).
  float degenerate_ratio = 0.05f;
  float degenerate_conflict_margin = 0.02f;  // [0, 1]
  // Runs are compared (prediction vs coarse pose, free vs held) on inlier fraction less
  // conflict_weight times the fraction of points that land in known free space (grid cells
  // with tsd >= search.free_tsd): a point in unknown space is no evidence either way, a point
  // where earlier beams passed through is evidence against the pose. [0, 1]; 0: inliers only.
  float conflict_weight = 1.0f;
};

struct RegistrationResult {
  Pose2 pose;              // world <- sensor
  Pose2 start;             // world <- sensor: where the chosen ICP run started (prediction or
                           // coarse-search pose); the plausibility limits apply to start -> pose
  bool valid = false;      // passed the residual checks
  bool converged = false;  // the last update was below the thresholds
  bool coarse_used = false;
  bool degenerate_held = false;  // the pose along a degenerate direction is the prediction's
  float stiffness_ratio = 1.0f;  // weakest / strongest stiffness of the chosen run (scaled)
  float coarse_score = 0.0f;  // mean coarse-search score of the start, when coarse_used
  int iterations = 0;         // ICP iterations of the chosen run (all runs: total_iterations)
  int total_iterations = 0;
  int correspondences = 0;
  float inlier_fraction = 0.0f;  // inliers / scan points
  float rms = 0.0f;              // m: point-to-line residual RMS over the inliers
  float conflict_fraction = 0.0f;  // points in known free space / scan points (align() only)
  // Projector onto the directions held at the prior in the last iteration (zero when none),
  // in yaw-scaled pose units (x m, y m, yaw * weak_length m).
  Eigen::Matrix3d weak = Eigen::Matrix3d::Zero();
  double weak_length = 1.0;  // m
  // Gauss-Newton normal matrix of the last iteration (before damping), in (x, y, yaw) units.
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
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
                         const Pose2& start, const Pose2& prior) const {
    return icp(points, model, start, prior, options_.icp.weak_ratio);
  }
  RegistrationResult icp(std::span<const Eigen::Vector2f> points, const Model& model,
                         const Pose2& start) const {
    return icp(points, model, start, start);
  }
  void index(const Model& model) { index_.build(model.points); }
  // Fraction of the points (sensor frame) that land at `pose` in known free space of the grid
  // (tsd >= search.free_tsd): what RegistrationOptions::conflict_weight counts against a run.
  float conflict_fraction(std::span<const Eigen::Vector2f> points, const TsdGrid& grid,
                          const Pose2& pose) const;

  const RegistrationOptions& options() const { return options_; }

 private:
  RegistrationResult icp(std::span<const Eigen::Vector2f> points, const Model& model,
                         const Pose2& start, const Pose2& prior, float weak_ratio) const;
  // Sets r.conflict_fraction (RegistrationOptions::conflict_weight > 0).
  void score_conflicts(std::span<const Eigen::Vector2f> points, const TsdGrid& grid,
                       RegistrationResult& r) const;
  float fit(const RegistrationResult& r) const {
    return r.inlier_fraction - options_.conflict_weight * r.conflict_fraction;
  }
  RegistrationResult choose(std::span<const Eigen::Vector2f> points, const Model& model,
                            const TsdGrid& grid, const Pose2& prediction);
  // RegistrationOptions::degenerate_ratio: `chosen`, or its re-run held at the prediction.
  RegistrationResult hold_if_degenerate(std::span<const Eigen::Vector2f> points,
                                        const Model& model, const TsdGrid& grid,
                                        const Pose2& prediction,
                                        RegistrationResult chosen) const;

  RegistrationOptions options_;
  ModelIndex index_;
  CorrelativeSearch search_;
};

}  // namespace refmap::slam
