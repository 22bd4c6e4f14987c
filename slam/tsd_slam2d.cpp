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

TsdSlam2d::TsdSlam2d(const TsdSlam2dOptions& options, const BeamGeometry& beams, const Pose2& start)
    : options_(options),
      beams_(beams),
      model_beams_(model_geometry(beams, options.model_angle_margin, options.model_oversampling)),
      map_(options.grid),
      registration_(options.registration),
      pose_(start),
      last_push_(start) {
  const auto m = static_cast<std::size_t>(model_beams_.count);
  model_.points.reserve(m);
  model_.normals.reserve(m);
  model_.beams.reserve(m);
  scan_.reserve(static_cast<std::size_t>(beams.count));
  registration_scan_.reserve(static_cast<std::size_t>(beams.count));
}

ScanResult TsdSlam2d::process(std::span<const Eigen::Vector2f> points) {
  const std::span<const Eigen::Vector2f> scan = in_range(points);
  ScanResult r;
  r.prediction = predict();
  if (scans_++ == 0) {  // the first scan founds the map
    const auto t0 = Clock::now();
    map_.push(scan, pose_, beams_.angle_increment);
    r.push_us = micros_since(t0);
    r.pose = pose_;
    r.accepted = r.pushed = true;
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
  const RegistrationResult reg = registration_.align(thin(scan), model_, map_, r.prediction);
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
  velocity_ = r.accepted ? between(previous, pose_) : Pose2{};  // lost: stop extrapolating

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
