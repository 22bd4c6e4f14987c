#include "slam/registration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace refmap::slam {

namespace {

// Inlier fraction less the coarse search's motion prior relative to the prediction: among
// near-equal fits (a corridor, a symmetric room) the pose nearer the prediction wins.
float fit_score(const RegistrationResult& r, const Pose2& prediction,
                const CorrelativeSearchOptions& search) {
  const Pose2 d = between(prediction, r.pose);
  return r.inlier_fraction - static_cast<float>(search.prior_translation * (d.x * d.x + d.y * d.y) +
                                                search.prior_rotation * d.yaw * d.yaw);
}

// How far an ICP run moved from its start (m + rad): what the plausibility limits judge.
double refinement(const RegistrationResult& r) {
  const Pose2 d = between(r.start, r.pose);
  return std::hypot(d.x, d.y) + std::abs(d.yaw);
}

// Lifts every eigenvalue of H below ratio * the largest to that level, the added stiffness
// pulling toward `prior` (a quadratic prior restricted to the weak eigenvectors). The
// eigenvectors are taken with yaw scaled by `length` (the scan's RMS range, m) so that metres
// and radians compare. Returns the projector onto the weak directions (scaled units).
Eigen::Matrix3d hold_weak_directions(Eigen::Matrix3d& H, Eigen::Vector3d& g, const Pose2& pose,
                                     const Pose2& prior, float ratio, double length) {
  const Eigen::Vector3d scale(1.0, 1.0, 1.0 / length);  // p' = p / scale: yaw in metres
  const Eigen::Matrix3d Hs = scale.asDiagonal() * H * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Hs);
  Eigen::Matrix3d weak = Eigen::Matrix3d::Zero();
  if (eig.info() != Eigen::Success) return weak;
  const Eigen::Vector3d& values = eig.eigenvalues();  // ascending
  const double floor = ratio * values(2);
  const Eigen::Vector3d offset =
      Eigen::Vector3d(pose.x - prior.x, pose.y - prior.y, wrap_angle(pose.yaw - prior.yaw))
          .cwiseQuotient(scale);
  for (int i = 0; i < 2; ++i) {
    if (!(values(i) < floor)) break;
    const Eigen::Vector3d v = eig.eigenvectors().col(i);
    const Eigen::Vector3d u = v.cwiseProduct(scale.cwiseInverse());  // d/dp of v . p'
    const double k = floor - values(i);
    H.noalias() += k * u * u.transpose();
    g.noalias() += (k * v.dot(offset)) * u;
    weak.noalias() += v * v.transpose();
  }
  return weak;
}

}  // namespace

Registration::Registration(const RegistrationOptions& options)
    : options_(options), index_(options.icp.max_correspondence), search_(options.search) {}

RegistrationResult Registration::icp(std::span<const Eigen::Vector2f> points, const Model& model,
                                     const Pose2& start, const Pose2& prior) const {
  const IcpOptions& o = options_.icp;
  RegistrationResult r;
  r.pose = start;
  r.start = start;
  float kernel = o.kernel_start;
  double range2 = 0.0;
  for (const auto& p : points) range2 += p.squaredNorm();
  const double length = std::max(1.0, std::sqrt(range2 / std::max<std::size_t>(1, points.size())));
  for (int it = 0; it < o.max_iterations; ++it) {
    const float c = static_cast<float>(std::cos(r.pose.yaw));
    const float s = static_cast<float>(std::sin(r.pose.yaw));
    const Eigen::Vector2f t(static_cast<float>(r.pose.x), static_cast<float>(r.pose.y));
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const float k2 = kernel * kernel;
    for (const auto& p : points) {
      const Eigen::Vector2f rp(c * p.x() - s * p.y(), s * p.x() + c * p.y());  // world, rotated
      const Eigen::Vector2f q = rp + t;
      const int j = index_.nearest(q, o.max_correspondence);
      if (j < 0) continue;
      const Eigen::Vector2f& n = model.normals[static_cast<std::size_t>(j)];
      const float e = n.dot(q - model.points[static_cast<std::size_t>(j)]);  // point-to-line
      const float u = 1.0f + e * e / k2;
      const double w = 1.0 / (u * u);  // Geman-McClure
      const Eigen::Vector3d J(n.x(), n.y(), n.y() * rp.x() - n.x() * rp.y());
      H.noalias() += w * J * J.transpose();
      g.noalias() += (w * e) * J;
    }
    r.iterations = it + 1;
    H.diagonal().array() += 1e-9 + 1e-6 * H.trace();  // damping for degenerate corridors
    if (o.weak_ratio > 0.0f) {
      r.weak = hold_weak_directions(H, g, r.pose, prior, o.weak_ratio, length);
      r.weak_length = length;
    }
    const Eigen::Vector3d delta = -H.ldlt().solve(g);
    if (!delta.allFinite()) break;
    r.pose.x += delta.x();
    r.pose.y += delta.y();
    r.pose.yaw = wrap_angle(r.pose.yaw + delta.z());
    const bool tiny = std::hypot(delta.x(), delta.y()) < o.converged_translation &&
                      std::abs(delta.z()) < o.converged_rotation;
    if (tiny && kernel <= o.kernel_min) {
      r.converged = true;
      break;
    }
    kernel = std::max(o.kernel_min, kernel * o.kernel_decay);
  }
  // Residual check at the final pose.
  int inliers = 0;
  double sq = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector2f q = r.pose * p;
    const int j = index_.nearest(q, o.max_correspondence);
    if (j < 0) continue;
    ++r.correspondences;
    const float e = model.normals[static_cast<std::size_t>(j)].dot(
        q - model.points[static_cast<std::size_t>(j)]);
    if (std::abs(e) < o.inlier_distance) {
      ++inliers;
      sq += static_cast<double>(e) * e;
    }
  }
  r.total_iterations = r.iterations;
  r.inlier_fraction = points.empty() ? 0.0f : static_cast<float>(inliers) / points.size();
  r.rms = inliers > 0 ? static_cast<float>(std::sqrt(sq / inliers)) : 0.0f;
  r.valid = r.correspondences >= options_.min_correspondences &&
            r.inlier_fraction >= options_.min_inlier_fraction;
  return r;
}

RegistrationResult Registration::align(std::span<const Eigen::Vector2f> points, const Model& model,
                                       const TsdGrid& grid, const Pose2& prediction) {
  index_.build(model.points);
  RegistrationResult best = icp(points, model, prediction, prediction);
  const bool search = options_.coarse == CoarseSearchMode::kAlways ||
                      (options_.coarse == CoarseSearchMode::kOnPoorFit &&
                       (!best.valid || best.inlier_fraction < options_.good_fit));
  if (!search) return best;
  const SearchCandidate candidate = search_.search(grid, points, prediction);
  if (!candidate.found) return best;
  RegistrationResult r = icp(points, model, candidate.pose, prediction);
  // The search may correct the pose where the scan constrains it; along a direction it does
  // not (r.weak), a jump away from the prediction's run is no evidence: start again from the
  // coarse pose with that component taken from the prediction's run.
  const Eigen::Vector3d scale(1.0, 1.0, r.weak_length);
  const Eigen::Vector3d jump =
      r.weak * Eigen::Vector3d(r.pose.x - best.pose.x, r.pose.y - best.pose.y,
                               wrap_angle(r.pose.yaw - best.pose.yaw))
                   .cwiseProduct(scale);
  if (jump.head<2>().norm() + std::abs(jump.z()) > options_.same_translation) {
    const Eigen::Vector3d back = jump.cwiseQuotient(scale);
    const Pose2 start{r.pose.x - back.x(), r.pose.y - back.y(), wrap_angle(r.pose.yaw - back.z())};
    const int iterations = r.total_iterations;
    r = icp(points, model, start, prediction);
    r.total_iterations += iterations;
  }
  r.coarse_used = true;
  r.coarse_score = candidate.score;
  r.total_iterations += best.total_iterations;
  // Both runs reaching the same pose: the one that moved less from its start wins (the limits
  // apply to that refinement); otherwise the better fit, ties going to the nearer pose.
  const Pose2 d = between(best.pose, r.pose);
  const bool same =
      std::hypot(d.x, d.y) < options_.same_translation && std::abs(d.yaw) < options_.same_rotation;
  const bool take = same ? refinement(r) < refinement(best)
                         : fit_score(r, prediction, options_.search) >
                               fit_score(best, prediction, options_.search);
  if (take) return r;
  best.total_iterations = r.total_iterations;
  return best;
}

}  // namespace refmap::slam
