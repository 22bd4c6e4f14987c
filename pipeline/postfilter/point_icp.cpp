#include "pipeline/postfilter/point_icp.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "slam/model_index.hpp"

namespace refmap::pipeline::postfilter {

namespace {

// Unit normal of the target surface at each target point: the minor axis of its neighbours
// within `radius` (bucket grid); zero where fewer than three points give no direction.
std::vector<Eigen::Vector2f> target_normals(std::span<const Eigen::Vector2f> target, float radius) {
  std::unordered_map<std::int64_t, std::vector<int>> buckets;
  const auto key = [](int ix, int iy) {
    return (static_cast<std::int64_t>(ix) << 32) ^ (iy & 0xFFFFFFFFLL);
  };
  const auto cell = [radius](float v) { return static_cast<int>(std::floor(v / radius)); };
  for (std::size_t i = 0; i < target.size(); ++i) {
    buckets[key(cell(target[i].x()), cell(target[i].y()))].push_back(static_cast<int>(i));
  }
  std::vector<Eigen::Vector2f> normals(target.size(), Eigen::Vector2f::Zero());
  for (std::size_t i = 0; i < target.size(); ++i) {
    const Eigen::Vector2f& p = target[i];
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    int n = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const auto it = buckets.find(key(cell(p.x()) + dx, cell(p.y()) + dy));
        if (it == buckets.end()) continue;
        for (const int j : it->second) {
          const Eigen::Vector2f& q = target[static_cast<std::size_t>(j)];
          if ((q - p).squaredNorm() > radius * radius) continue;
          const Eigen::Vector2d d = q.cast<double>();
          mean += d;
          scatter += d * d.transpose();
          ++n;
        }
      }
    }
    if (n < 3) continue;
    mean /= n;
    scatter = scatter / n - mean * mean.transpose();
    // Minor axis of the 2 x 2 scatter: perpendicular to the major one.
    const double theta = 0.5 * std::atan2(2.0 * scatter(0, 1), scatter(0, 0) - scatter(1, 1));
    normals[i] =
        Eigen::Vector2f(static_cast<float>(-std::sin(theta)), static_cast<float>(std::cos(theta)));
  }
  return normals;
}

}  // namespace

PointIcpResult point_icp(std::span<const Eigen::Vector2f> source,
                         std::span<const Eigen::Vector2f> target, const PointIcpOptions& options) {
  PointIcpResult result;
  if (source.empty() || target.empty()) return result;
  slam::ModelIndex index(options.max_correspondence_m);
  index.build(target);
  // Point-to-line where the target has a direction (a regularly sampled wall otherwise holds a
  // point-to-point fit one sample spacing short of the true motion), point-to-point elsewhere.
  const std::vector<Eigen::Vector2f> normals = target_normals(target, options.normal_radius_m);

  slam::Pose2 transform;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    result.iterations = iteration + 1;
    // Gauss-Newton on (tx, ty, theta) about the current transform.
    Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    int pairs = 0;
    const auto add_row = [&](const Eigen::Vector2d& n, const Eigen::Vector2d& moved,
                             const Eigen::Vector2d& q) {
      const Eigen::Vector3d j(n.x(), n.y(), n.dot(Eigen::Vector2d(-moved.y(), moved.x())));
      const double r = n.dot(moved - q);
      hessian += j * j.transpose();
      gradient += j * r;
    };
    for (const Eigen::Vector2f& s : source) {
      const Eigen::Vector2f moved = transform * s;
      const int nearest = index.nearest(moved, options.max_correspondence_m);
      if (nearest < 0) continue;
      ++pairs;
      const Eigen::Vector2d m = moved.cast<double>();
      const Eigen::Vector2d q = target[static_cast<std::size_t>(nearest)].cast<double>();
      const Eigen::Vector2f& n = normals[static_cast<std::size_t>(nearest)];
      if (n.squaredNorm() > 0.5f) {
        add_row(n.cast<double>(), m, q);
      } else {
        add_row({1.0, 0.0}, m, q);
        add_row({0.0, 1.0}, m, q);
      }
    }
    result.correspondences = pairs;
    if (pairs < options.min_correspondences) return result;
    // Damping: a lone wall (a corridor) leaves the motion along it free; without it the step
    // there is noise over nearly nothing and never settles.
    hessian += 1e-3 * hessian.trace() / 3.0 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d step = hessian.ldlt().solve(-gradient);
    const slam::Pose2 update{step.x(), step.y(), step.z()};
    transform = update * transform;
    if (std::hypot(update.x, update.y) < options.converged_translation_m &&
        std::abs(update.yaw) < options.converged_rotation_rad) {
      result.converged = true;
      break;
    }
  }
  result.transform = transform;
  int inliers = 0;
  double squared = 0.0;
  for (const Eigen::Vector2f& s : source) {
    const Eigen::Vector2f moved = transform * s;
    const int nearest = index.nearest(moved, options.inlier_m);
    if (nearest < 0) continue;
    ++inliers;
    squared += (moved - target[static_cast<std::size_t>(nearest)]).cast<double>().squaredNorm();
  }
  result.fitness = static_cast<float>(inliers) / static_cast<float>(source.size());
  result.rms_m = inliers > 0 ? static_cast<float>(std::sqrt(squared / inliers)) : 0.0f;
  return result;
}

}  // namespace refmap::pipeline::postfilter
