#include "slam/registration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace refmap::slam {

namespace {

// Inlier fraction less the coarse search's motion prior relative to the prediction: among
// near-equal fits (a corridor, a symmetric room) the pose nearer the prediction wins.
float fit_score(float fit, const RegistrationResult& r, const Pose2& prediction,
                const CorrelativeSearchOptions& search) {
  const Pose2 d = between(prediction, r.pose);
  return fit - static_cast<float>(search.prior_translation * (d.x * d.x + d.y * d.y) +
                                                search.prior_rotation * d.yaw * d.yaw);
}

// Pose difference to - from in yaw-scaled units (x m, y m, yaw * length m).
Eigen::Vector3d scaled_difference(const Pose2& from, const Pose2& to, double length) {
  return {to.x - from.x, to.y - from.y, wrap_angle(to.yaw - from.yaw) * length};
}

Pose2 shifted(const Pose2& p, const Eigen::Vector3d& scaled, double length) {
  return {p.x + scaled.x(), p.y + scaled.y(), wrap_angle(p.yaw + scaled.z() / length)};
}

// RegistrationOptions::degenerate_ratio: the projector onto the eigenvectors of a run's normal
// matrix (yaw scaled by the scan's RMS range) whose stiffness is below `ratio` times the
// strongest (zero when none), and the weakest / strongest stiffness.
struct Stiffness {
  Eigen::Matrix3d weak = Eigen::Matrix3d::Zero();
  float ratio = 1.0f;
};

Stiffness stiffness(const RegistrationResult& r, double ratio) {
  Stiffness out;
  const Eigen::Vector3d scale(1.0, 1.0, 1.0 / r.weak_length);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scale.asDiagonal() * r.hessian *
                                                           scale.asDiagonal());
  const Eigen::Vector3d& values = eig.eigenvalues();  // ascending
  if (eig.info() != Eigen::Success || !(values(2) > 0.0)) return out;
  out.ratio = static_cast<float>(values(0) / values(2));
  for (int i = 0; i < 2 && values(i) < ratio * values(2); ++i) {
    out.weak.noalias() += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose();
  }
  return out;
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
                                     const Pose2& start, const Pose2& prior,
                                     float weak_ratio) const {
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
    r.hessian = H;
    H.diagonal().array() += 1e-9 + 1e-6 * H.trace();  // damping for degenerate corridors
    r.weak_length = length;
    if (weak_ratio > 0.0f) r.weak = hold_weak_directions(H, g, r.pose, prior, weak_ratio, length);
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
  return hold_if_degenerate(points, model, grid, prediction,
                            choose(points, model, grid, prediction));
}

float Registration::conflict_fraction(std::span<const Eigen::Vector2f> points,
                                      const TsdGrid& grid, const Pose2& pose) const {
  if (points.empty()) return 0.0f;
  int conflicts = 0;
  for (const auto& p : points) {
    const TsdCell* c = grid.cell_at(pose * p);
    if (c != nullptr && c->weight > 0.0f && c->tsd >= options_.search.free_tsd) ++conflicts;
  }
  return static_cast<float>(conflicts) / static_cast<float>(points.size());
}

void Registration::score_conflicts(std::span<const Eigen::Vector2f> points, const TsdGrid& grid,
                                   RegistrationResult& r) const {
  if (options_.conflict_weight > 0.0f) r.conflict_fraction = conflict_fraction(points, grid, r.pose);
}

RegistrationResult Registration::hold_if_degenerate(std::span<const Eigen::Vector2f> points,
                                                    const Model& model, const TsdGrid& grid,
                                                    const Pose2& prediction,
                                                    RegistrationResult chosen) const {
  const Stiffness st = stiffness(chosen, options_.degenerate_ratio);
  chosen.stiffness_ratio = st.ratio;
  if (st.weak.isZero()) return chosen;
  // Start on the chosen pose with its weak components moved to the prediction's.
  const Pose2 start = shifted(
      chosen.pose,
      st.weak * scaled_difference(chosen.pose, prediction, chosen.weak_length),
      chosen.weak_length);
  RegistrationResult held = icp(points, model, start, prediction, options_.degenerate_ratio);
  held.start = chosen.start;  // the limits judge the whole way from the chosen run's start
  held.total_iterations += chosen.total_iterations;
  held.coarse_used = chosen.coarse_used;
  held.coarse_score = chosen.coarse_score;
  held.stiffness_ratio = chosen.stiffness_ratio;
  score_conflicts(points, grid, chosen);
  score_conflicts(points, grid, held);
  // Along the held direction the inlier count is no evidence (it rewards sliding points onto the
  // map's known extent); points landing in known free space are.
  if (!held.valid ||
      held.conflict_fraction > chosen.conflict_fraction + options_.degenerate_conflict_margin) {
    chosen.total_iterations = held.total_iterations;
    return chosen;
  }
  held.degenerate_held = true;
  return held;
}

RegistrationResult Registration::choose(std::span<const Eigen::Vector2f> points,
                                        const Model& model, const TsdGrid& grid,
                                        const Pose2& prediction) {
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
  // apply to that refinement); otherwise the better fit, ties going to the nearer pose. Runs
  // that differ only along a degenerate direction (degenerate_ratio) reached the same optimum:
  // the scan does not tell them apart, and hold_if_degenerate() settles that direction.
  Eigen::Vector3d d = scaled_difference(best.pose, r.pose, r.weak_length);
  if (options_.degenerate_ratio > 0.0f) d -= stiffness(r, options_.degenerate_ratio).weak * d;
  const bool same = d.head<2>().norm() < options_.same_translation &&
                    std::abs(d.z()) / r.weak_length < options_.same_rotation;
  if (!same) {
    score_conflicts(points, grid, r);
    score_conflicts(points, grid, best);
  }
  const bool take = same ? refinement(r) < refinement(best)
                         : fit_score(fit(r), r, prediction, options_.search) >
                               fit_score(fit(best), best, prediction, options_.search);
  if (take) return r;
  best.total_iterations = r.total_iterations;
  return best;
}

}  // namespace refmap::slam
