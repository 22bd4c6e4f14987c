#include "slam/tsd_slam2d.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace refmap::slam {

namespace {

using Clock = std::chrono::steady_clock;

BeamGeometry model_geometry(const BeamGeometry& b, float margin, int oversampling) {
  BeamGeometry m = b;
  const int k = std::max(1, oversampling);
  const int extra = static_cast<int>(std::ceil(margin / b.angle_increment));
  m.angle_increment = b.angle_increment / static_cast<float>(k);
  m.angle_min = b.angle_min - static_cast<float>(extra) * b.angle_increment;
  m.count = (b.count - 1 + 2 * extra) * k + 1;
  return m;
}

std::int64_t micros_since(Clock::time_point t0) {
  return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count();
}

}  // namespace

const char* to_string(LostReason reason) {
  switch (reason) {
    case LostReason::kRejections:
      return "consecutive rejected registrations";
    case LostReason::kTimeout:
      return "no accepted registration for too long";
    case LostReason::kNone:
      break;
  }
  return "tracking";
}

TsdSlam2d::TsdSlam2d(const TsdSlam2dOptions& options, const BeamGeometry& beams, const Pose2& start)
    : options_(options),
      beams_(beams),
      model_beams_(model_geometry(beams, options.model_angle_margin, options.model_oversampling)),
      map_(options.grid),
      registration_(options.registration),
      pose_(start),
      last_push_(start),
      wide_(options.registration.search) {
  const auto m = static_cast<std::size_t>(model_beams_.count);
  model_.points.reserve(m);
  model_.normals.reserve(m);
  model_.beams.reserve(m);
  scan_.reserve(static_cast<std::size_t>(beams.count));
  registration_scan_.reserve(static_cast<std::size_t>(beams.count));
}

ScanResult TsdSlam2d::process(std::span<const Eigen::Vector2f> points, double stamp_s) {
  const std::span<const Eigen::Vector2f> scan = in_range(points);
  ScanResult r;
  r.prediction = predict();
  if (scans_++ == 0) {  // the first scan founds the map
    const auto t0 = Clock::now();
    map_.push(scan, pose_, beams_.angle_increment);
    r.push_us = micros_since(t0);
    r.pose = pose_;
    r.accepted = r.pushed = true;
    last_accepted_scan_ = scans_;
    last_accepted_stamp_ = stamp_s;
    return r;
  }
  auto t0 = Clock::now();
  r.model_reused = model_valid_for(r.prediction);
  if (!r.model_reused) {
    raycast(map_, r.prediction, model_beams_, options_.raycast, model_);  // Algorithm 4
    model_pose_ = r.prediction;
    model_stale_ = false;
    r.raycast_us = micros_since(t0);
  }

  t0 = Clock::now();
  const std::span<const Eigen::Vector2f> points_used = thin(scan);
  RegistrationResult reg = registration_.align(points_used, model_, map_, r.prediction);
  search_wide(points_used, r.prediction, stamp_s, reg, r);
  r.registration_us = micros_since(t0);
  r.iterations = reg.total_iterations;
  r.residual = reg.rms;
  r.inlier_fraction = reg.inlier_fraction;
  r.coarse_used = reg.coarse_used;
  r.degenerate_held = reg.degenerate_held;
  r.stiffness_ratio = reg.stiffness_ratio;

  // Thesis limits on the ICP refinement from its start (the prediction, or the coarse-search
  // pose that replaced it): a large genuine motion found by the search is legal, a runaway ICP
  // is not.
  r.accepted = reg.valid && plausible(reg.start, reg.pose);
  const Pose2 previous = pose_;
  pose_ = r.accepted ? reg.pose : r.prediction;
  if (!r.accepted) {
    ++rejected_;
    model_stale_ = true;  // lost: the next model is raycast at the next prediction
  }
  if (r.accepted && r.relocalised) ++relocalisations_;
  track(r.accepted, stamp_s, r);
  // Lost, or found again by the wide search (a jump, not a motion to extrapolate): the next
  // prediction starts from the pose alone.
  velocity_ = r.accepted && !r.relocalised ? between(previous, pose_) : Pose2{};

  if (r.accepted && moved_enough()) {  // Algorithm 3, lines 6-8
    t0 = Clock::now();
    map_.push(scan, pose_, beams_.angle_increment);  // Algorithm 6
    r.push_us = micros_since(t0);
    last_push_ = pose_;
    model_stale_ = true;
    r.pushed = true;
  }
  r.pose = pose_;
  return r;
}

float TsdSlam2d::widening(double stamp_s) const {
  // Scans since the last accepted one, or that time in usual intervals (1 on the scan that
  // follows an accepted one).
  double elapsed = static_cast<double>(scans_ - last_accepted_scan_);
  const double dt = stamp_s - last_accepted_stamp_;
  if (std::isfinite(dt) && dt > 0.0 && scan_interval_s_ > 0.0) elapsed = dt / scan_interval_s_;
  return static_cast<float>(std::max(1.0, elapsed));
}

void TsdSlam2d::search_wide(std::span<const Eigen::Vector2f> points, const Pose2& prediction,
                            double stamp_s, RegistrationResult& reg, ScanResult& r) {
  const WideSearchOptions& w = options_.wide_search;
  if (!w.enabled) return;
  const bool local_ok = reg.valid && plausible(reg.start, reg.pose);
  const bool ambiguous = local_ok && reg.inlier_fraction < w.ambiguous_fit;
  if (local_ok && !ambiguous && consecutive_rejections_ == 0) return;
  r.wide_search = true;
  ++wide_searches_;
  const float k = widening(stamp_s);
  r.wide_window_translation = std::min(w.max_window_translation, w.window_translation * k);
  wide_.set_window(r.wide_window_translation,
                   std::min(w.max_window_rotation, w.window_rotation * k));
  const SearchCandidate candidate = wide_.search(map_, points, prediction);
  if (!candidate.found) return;
  // The model raycast at the prediction may not cover the candidate's view.
  raycast(map_, candidate.pose, model_beams_, options_.raycast, model_);
  model_pose_ = candidate.pose;
  registration_.index(model_);
  RegistrationResult wide = registration_.icp(points, model_, candidate.pose);
  if (!wide.valid || !plausible(wide.start, wide.pose)) return;
  const float wide_fit =
      wide.inlier_fraction - registration_.conflict_fraction(points, map_, wide.pose);
  if (wide_fit < w.min_fit) return;
  if (local_ok) {  // ambiguous: the wide pose must fit clearly better
    const float local_fit =
        reg.inlier_fraction - registration_.conflict_fraction(points, map_, reg.pose);
    if (!(wide_fit > local_fit + w.better_fit_margin)) return;
  }
  wide.total_iterations += reg.total_iterations;
  wide.coarse_used = true;
  wide.coarse_score = candidate.score;
  reg = wide;
  r.relocalised = true;
}

void TsdSlam2d::track(bool accepted, double stamp_s, ScanResult& r) {
  const WideSearchOptions& w = options_.wide_search;
  if (accepted) {
    const double dt = stamp_s - last_accepted_stamp_;
    if (consecutive_rejections_ == 0 && std::isfinite(dt) && dt > 0.0) {  // usual interval
      scan_interval_s_ = scan_interval_s_ > 0.0 ? 0.9 * scan_interval_s_ + 0.1 * dt : dt;
    }
    r.track_recovered = lost_reason_ != LostReason::kNone;
    lost_reason_ = LostReason::kNone;
    consecutive_rejections_ = 0;
    last_accepted_scan_ = scans_;
    last_accepted_stamp_ = stamp_s;
    return;
  }
  ++consecutive_rejections_;
  if (lost_reason_ != LostReason::kNone) return;
  const double since = stamp_s - last_accepted_stamp_;
  if (consecutive_rejections_ >= w.lost_after_rejections) {
    lost_reason_ = LostReason::kRejections;
  } else if (std::isfinite(since) && since >= w.lost_after_s) {
    lost_reason_ = LostReason::kTimeout;
  }
  r.track_lost = lost_reason_ != LostReason::kNone;
  r.lost_reason = lost_reason_;
}

bool TsdSlam2d::restore(TsdGrid map, const Pose2& pose) {
  if (map.tile_exp() != map_.tile_exp() || map.cell_size() != map_.cell_size() ||
      map.truncation() != map_.truncation()) {
    return false;
  }
  map_ = std::move(map);
  pose_ = pose;
  last_push_ = pose;
  velocity_ = Pose2{};
  model_stale_ = true;
  consecutive_rejections_ = 0;
  lost_reason_ = LostReason::kNone;
  scans_ = std::max<std::int64_t>(scans_, 1);  // the map is founded: register the next scan
  return true;
}

Pose2 TsdSlam2d::predict() const {
  const double k = options_.motion_damping;
  return pose_ * Pose2{k * velocity_.x, k * velocity_.y, k * velocity_.yaw};
}

bool TsdSlam2d::plausible(const Pose2& start, const Pose2& estimate) const {
  const Pose2 correction = between(start, estimate);
  return std::hypot(correction.x, correction.y) <= options_.max_correction_translation &&
         std::abs(std::sin(correction.yaw)) <= options_.max_correction_sin_rotation &&
         std::cos(correction.yaw) > 0.0;
}

bool TsdSlam2d::moved_enough() const {
  const Pose2 m = between(last_push_, pose_);
  return std::hypot(m.x, m.y) >= options_.push_min_translation ||
         std::abs(m.yaw) >= options_.push_min_rotation;
}

bool TsdSlam2d::model_valid_for(const Pose2& prediction) const {
  if (model_stale_) return false;
  const Pose2 m = between(model_pose_, prediction);
  return std::hypot(m.x, m.y) < options_.model_refresh_translation &&
         std::abs(m.yaw) < options_.model_refresh_rotation;
}

std::span<const Eigen::Vector2f> TsdSlam2d::thin(std::span<const Eigen::Vector2f> points) {
  const float spacing = options_.registration_point_spacing;
  if (!(spacing > 0.0f)) return points;
  registration_scan_.clear();
  const float s2 = spacing * spacing;
  for (const auto& p : points) {
    if (registration_scan_.empty() || (p - registration_scan_.back()).squaredNorm() >= s2) {
      registration_scan_.push_back(p);
    }
  }
  return registration_scan_;
}

std::span<const Eigen::Vector2f> TsdSlam2d::in_range(std::span<const Eigen::Vector2f> points) {
  scan_.clear();
  const float lo2 = options_.min_range * options_.min_range;
  const float hi2 = options_.max_range * options_.max_range;
  for (const auto& p : points) {
    const float r2 = p.squaredNorm();
    if (r2 >= lo2 && r2 <= hi2 && r2 > 0.0f && p.allFinite()) scan_.push_back(p);
  }
  return scan_;
}

}  // namespace refmap::slam
