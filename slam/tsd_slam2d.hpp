// TSD-SLAM front end for a 2D scanner (thesis section 4.4, Algorithm 3): per scan,
// predict -> raycast the model at the prediction (only after a push or a large predicted move;
// otherwise the previous world-frame model is reused) -> register -> accept/reject -> push when
// moved enough -> publish the pose. Single-threaded; no allocation per scan after warm-up
// (except the first touch of a map partition).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "slam/beam_geometry.hpp"
#include "slam/pose2.hpp"
#include "slam/raycast.hpp"
#include "slam/registration.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

struct TsdSlam2dOptions {
  TsdGridOptions grid;
  RaycastOptions raycast;
  RegistrationOptions registration;
  // The model is raycast over the sensor's field of view widened by this margin on each side
  // (the prediction may be off) with `model_oversampling` rays per beam.
  float model_angle_margin = 0.35f;  // rad (20 deg)
  int model_oversampling = 1;
  // The model is in the world frame, so it stays valid while the sensor moves a little: it is
  // raycast again only after the map changed (a push) or when the prediction is this far from
  // the pose of the last raycast.
  float model_refresh_translation = 0.10f;  // m
  float model_refresh_rotation = 0.05f;     // rad (~3 deg)
  // Registration uses scan points at least this far from the previously used one (beam order,
  // sensor frame), so that near surfaces do not outweigh far ones; push uses every point.
  float registration_point_spacing = 0.015f;  // m; 0: all points
  float min_range = 0.0f;   // m (appendix A: min_range); shorter points are ignored
  float max_range = 30.0f;  // m (appendix A: max_range); longer points are ignored
  // Plausibility limits of the thesis (appendix A: reg_trs_max 1.0 m, reg_sin_rot_max 0.5),
  // applied to the ICP refinement relative to its start pose: the motion-model prediction, or
  // the coarse-search pose when the search replaced it (the search window bounds the rest).
  float max_correction_translation = 1.0f;  // m
  float max_correction_sin_rotation = 0.5f;
  // Constant-velocity motion model: prediction = pose * (damping * last motion).
  float motion_damping = 1.0f;
  // Push only after this much motion since the last push (Algorithm 3, line 6: epsilon_move).
  float push_min_translation = 0.05f;  // m
  float push_min_rotation = 0.035f;    // rad (2 deg)
};

struct ScanResult {
  Pose2 pose;             // world <- sensor, published
  Pose2 prediction;       // world <- sensor, from the motion model
  bool accepted = false;  // registration passed the residual checks and the limits
  bool pushed = false;
  bool coarse_used = false;
  bool degenerate_held = false;  // RegistrationOptions::degenerate_ratio: held at the prediction
  float stiffness_ratio = 1.0f;  // weakest / strongest stiffness of the registration
  bool model_reused = false;  // no raycast: the previous scan's model was still valid
  int iterations = 0;         // ICP iterations, all runs
  float residual = 0.0f;      // m: point-to-line RMS over inliers
  float inlier_fraction = 0.0f;
  std::int64_t raycast_us = 0;
  std::int64_t registration_us = 0;
  std::int64_t push_us = 0;
};

class TsdSlam2d {
 public:
  TsdSlam2d(const TsdSlam2dOptions& options, const BeamGeometry& beams, const Pose2& start = {});

  // One scan: end points in the sensor frame, in beam order (filtered echoes may be missing).
  ScanResult process(std::span<const Eigen::Vector2f> points);

  const Pose2& pose() const { return pose_; }
  const TsdGrid& map() const { return map_; }
  TsdGrid& map() { return map_; }  // for the map-editing interface (slam/tsd_edit.hpp)
  // After an edit through map(): the next scan raycasts a fresh model.
  void invalidate_model() { model_stale_ = true; }
  const Model& model() const { return model_; }
  // Resume from a checkpoint: continue on `map` from `pose` (no motion prior). False, and
  // nothing changed, when the map's geometry (side, cell size, truncation) differs from the
  // configured one.
  bool restore(TsdGrid map, const Pose2& pose);
  std::int64_t scans() const { return scans_; }
  std::int64_t rejected() const { return rejected_; }
  const TsdSlam2dOptions& options() const { return options_; }

 private:
  Pose2 predict() const;
  bool plausible(const Pose2& start, const Pose2& estimate) const;
  bool moved_enough() const;
  bool model_valid_for(const Pose2& prediction) const;
  std::span<const Eigen::Vector2f> thin(std::span<const Eigen::Vector2f> points);
  std::span<const Eigen::Vector2f> in_range(std::span<const Eigen::Vector2f> points);

  TsdSlam2dOptions options_;
  BeamGeometry beams_;
  BeamGeometry model_beams_;  // widened, oversampled rays for the model
  TsdGrid map_;
  Registration registration_;
  Model model_;
  std::vector<Eigen::Vector2f> scan_;               // range-filtered copy of the input
  std::vector<Eigen::Vector2f> registration_scan_;  // thinned scan_ for registration
  Pose2 model_pose_;                                // world <- sensor at the last raycast
  bool model_stale_ = true;                         // the map changed since the last raycast
  Pose2 pose_;
  Pose2 velocity_;  // last motion, previous sensor frame
  Pose2 last_push_;
  std::int64_t scans_ = 0;
  std::int64_t rejected_ = 0;
};

}  // namespace refmap::slam
