// ICP in 2D for the back-projection check (thesis section 6.1.3, transformationCheck()):
// nearest neighbours from slam::ModelIndex (a bucket grid), point-to-line residuals along the
// target's local normal (from its neighbours) where it has one, point-to-point elsewhere, a
// Gauss-Newton step on (x, y, yaw), stopped when the update is tiny. Points in any one frame
// (the world frame here).
#pragma once

#include <Eigen/Core>
#include <span>

#include "slam/pose2.hpp"

namespace refmap::pipeline::postfilter {

struct PointIcpOptions {
  int max_iterations = 50;
  float max_correspondence_m = 0.30f;     // nearest-neighbour gate
  float inlier_m = 0.05f;                 // "matched" for the fitness after the last iteration
  float converged_translation_m = 1e-3f;  // 1 mm, 1 mrad: far below the vote's 10 cm, 10 deg;
  float converged_rotation_rad = 1e-3f;   // noisy correspondences flip below that
  int min_correspondences = 3;
  float normal_radius_m = 0.10f;  // neighbours that give a target point its normal
};

struct PointIcpResult {
  slam::Pose2 transform;  // target <- source: target ~ transform * source
  bool converged = false;
  int iterations = 0;
  int correspondences = 0;  // within the gate, at the end
  float fitness = 0.0f;     // share of source points within inlier_m of a target point, at the end
  float rms_m = 0.0f;       // over the matched points, at the end
};

// Registers `source` to `target` starting from the identity.
PointIcpResult point_icp(std::span<const Eigen::Vector2f> source,
                         std::span<const Eigen::Vector2f> target, const PointIcpOptions& options);

}  // namespace refmap::pipeline::postfilter
