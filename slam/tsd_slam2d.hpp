// TSD-SLAM front end for a 2D scanner (thesis section 4.4, Algorithm 3): per scan,
// predict -> raycast the model at the prediction (only after a push or a large predicted move;
// otherwise the previous world-frame model is reused) -> register -> accept/reject -> push when
// moved enough -> publish the pose. Single-threaded; no allocation per scan after warm-up
// (except the first touch of a map partition).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "slam/beam_geometry.hpp"
#include "slam/pose2.hpp"
#include "slam/raycast.hpp"
#include "slam/registration.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

// Recovery when the local registration fails (slam2d.wide_search_*): a correlative search over
// a wide window of the map at the prediction, paid only on the scans that need it. After a
// rejection the robot keeps moving unseen, so while lost every scan is searched (relocalised)
// with a window that widens in proportion to the time since the last accepted scan, in units
// of the usual interval between scans (the scan count when the log has no usable time).
struct WideSearchOptions {
  bool enabled = true;
  float window_translation = 2.0f;      // m, each axis around the prediction
  float window_rotation = 1.5708f;      // rad (90 deg)
  float max_window_translation = 4.0f;  // m: the widening stops here ...
  float max_window_rotation = 3.1416f;  // rad: ... and here (the whole circle)
  // An accepted local fit with fewer inliers than this is ambiguous (the local coarse search ran
  // and still found no good fit): the wide search runs too and its pose wins when it fits better
  // by better_fit_margin (inlier fraction less the share of points in known free space). The
  // default is RegistrationOptions::good_fit's. 0: only on rejections.
  float ambiguous_fit = 0.6f;
  float better_fit_margin = 0.05f;
  // A pose from the wide search is a choice among many more hypotheses than the local one's, so
  // it needs more evidence than min_inlier_fraction: at least this inlier fraction less the
  // share in known free space (the default, good_fit's: a good fit).
  float min_fit = 0.6f;
  // The track counts as lost (one warning) after this many consecutive rejections, or this
  // long (s) without an accepted scan; the next accepted scan recovers it (one message).
  int lost_after_rejections = 3;
  float lost_after_s = 5.0f;
};

enum class LostReason : std::uint8_t { kNone, kRejections, kTimeout };
const char* to_string(LostReason reason);

struct TsdSlam2dOptions {
  WideSearchOptions wide_search;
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
  bool wide_search = false;  // the local registration failed or was ambiguous: wide search run
  bool relocalised = false;  // the pose came from the wide search
  float wide_window_translation = 0.0f;  // m: its half-width, when wide_search
  // The track was lost with this scan (lost_reason says why) / recovered with this scan; both
  // happen once per episode, for the operator's log.
  bool track_lost = false;
  bool track_recovered = false;
  LostReason lost_reason = LostReason::kNone;
  bool degenerate_held = false;  // RegistrationOptions::degenerate_ratio: held at the prediction
  float stiffness_ratio = 1.0f;  // weakest / strongest stiffness of the registration
  bool model_reused = false;     // no raycast: the previous scan's model was still valid
  int iterations = 0;            // ICP iterations, all runs
  float residual = 0.0f;         // m: point-to-line RMS over inliers
  float inlier_fraction = 0.0f;
  std::int64_t raycast_us = 0;
  std::int64_t registration_us = 0;
  std::int64_t push_us = 0;
};

class TsdSlam2d {
 public:
  TsdSlam2d(const TsdSlam2dOptions& options, const BeamGeometry& beams, const Pose2& start = {});

  // One scan: end points in the sensor frame, in beam order (filtered echoes may be missing);
  // `stamp_s` its time (s, any epoch; NaN: unknown), for the wide search's widening.
  ScanResult process(std::span<const Eigen::Vector2f> points,
                     double stamp_s = std::numeric_limits<double>::quiet_NaN());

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
  std::int64_t wide_searches() const { return wide_searches_; }
  std::int64_t relocalisations() const { return relocalisations_; }
  bool lost() const { return lost_reason_ != LostReason::kNone; }
  const TsdSlam2dOptions& options() const { return options_; }

 private:
  Pose2 predict() const;
  // WideSearchOptions: the window for a search `stamp_s` after the last accepted scan.
  float widening(double stamp_s) const;
  // The wide search and its ICP refinement; replaces `reg` when it is the better pose.
  void search_wide(std::span<const Eigen::Vector2f> points, const Pose2& prediction, double stamp_s,
                   RegistrationResult& reg, ScanResult& r);
  void track(bool accepted, double stamp_s, ScanResult& r);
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
  CorrelativeSearch wide_;
  std::int64_t wide_searches_ = 0;
  std::int64_t relocalisations_ = 0;
  // Track state: consecutive rejections, the last accepted scan and the usual interval.
  int consecutive_rejections_ = 0;
  std::int64_t last_accepted_scan_ = 0;
  double last_accepted_stamp_ = std::numeric_limits<double>::quiet_NaN();
  double scan_interval_s_ = 0.0;  // running mean of intervals between accepted scans
  LostReason lost_reason_ = LostReason::kNone;
};

}  // namespace refmap::slam
