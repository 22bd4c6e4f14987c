#include "pipeline/postfilter3d/reflection_plane.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pipeline/prefilter3d/votes3d.hpp"  // reflect_across

namespace refmap::pipeline::postfilter3d {

namespace {

// The valid points near the reflected echoes, with a surface normal each (from its neighbours,
// computed when first paired: most are never paired).
class Surfaces {
 public:
  Surfaces(std::span<const Eigen::Vector3f> valid, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
           float normal_radius)
      : cloud_(new pcl::PointCloud<pcl::PointXYZ>), radius_(normal_radius) {
    for (const Eigen::Vector3f& p : valid) {
      if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) {
        cloud_->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
      }
    }
    if (!cloud_->empty()) tree_.setInputCloud(cloud_);
    normals_.assign(cloud_->size(), Eigen::Vector3f::Zero());
    known_.assign(cloud_->size(), 0);
  }
  bool empty() const { return cloud_->empty(); }

  // The nearest valid point within `gate` and its surface normal; false if none or no surface
  // there (too few neighbours for a normal).
  bool pair(const Eigen::Vector3f& p, float gate, Eigen::Vector3f& q, Eigen::Vector3f& normal) {
    index_.resize(1);
    dist_.resize(1);
    if (tree_.nearestKSearch(pcl::PointXYZ(p.x(), p.y(), p.z()), 1, index_, dist_) < 1) return false;
    if (dist_[0] > gate * gate) return false;
    const auto i = static_cast<std::size_t>(index_[0]);
    if (!known_[i]) {
      known_[i] = 1;
      normals_[i] = surface_normal(i);
    }
    if (normals_[i].isZero()) return false;
    q = (*cloud_)[i].getVector3fMap();
    normal = normals_[i];
    return true;
  }

 private:
  Eigen::Vector3f surface_normal(std::size_t i) {
    if (tree_.radiusSearch((*cloud_)[i], radius_, index_, dist_) < 5) return Eigen::Vector3f::Zero();
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto k : index_) mean += (*cloud_)[static_cast<std::size_t>(k)].getVector3fMap().cast<double>();
    mean /= static_cast<double>(index_.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto k : index_) {
      const Eigen::Vector3d d = (*cloud_)[static_cast<std::size_t>(k)].getVector3fMap().cast<double>() - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    // Not a surface (a corner, an edge, a speck): no direction to measure the distance along.
    if (eig.eigenvalues()(0) > 0.1 * eig.eigenvalues()(1)) return Eigen::Vector3f::Zero();
    return eig.eigenvectors().col(0).cast<float>().normalized();
  }

  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud_;
  pcl::search::KdTree<pcl::PointXYZ> tree_;
  float radius_;
  std::vector<Eigen::Vector3f> normals_;
  std::vector<std::uint8_t> known_;
  pcl::Indices index_;
  std::vector<float> dist_;
};

struct Pass {
  int pairs = 0;
  double sum_sq = 0.0;
  double cost = 0.0;  // Huber over the paired echoes, an unpaired one as one at the gate

  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  float rms() const { return pairs > 0 ? static_cast<float>(std::sqrt(sum_sq / pairs)) : 0.0f; }
};

double huber(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 0.5 * a * a : k * (a - 0.5 * k);
}

// One Gauss-Newton pass over the plane {x : n.(x - c) = 0}, parameters (a, b, d): the normal
// turned to n + a u + b v and the plane moved by d along n. An echo b reflects to
// r = b - 2 h n, h = n.(b - c); paired with a valid point q of surface normal m, the residual is
// m.(r - q).
Pass linearise(const std::vector<Eigen::Vector3f>& echoes, const Eigen::Vector3f& n, const Eigen::Vector3f& c,
               Surfaces& surfaces, const ReflectionFitOptions& o) {
  const Eigen::Vector3f u = n.unitOrthogonal();
  const Eigen::Vector3f v = n.cross(u);
  Pass pass;
  Eigen::Vector3f q, m;
  for (const Eigen::Vector3f& b : echoes) {
    const Eigen::Vector3f rel = b - c;
    const float h = n.dot(rel);
    const Eigen::Vector3f r = b - 2.0f * h * n;
    if (!surfaces.pair(r, o.pair_m, q, m)) continue;
    const double res = m.dot(r - q);
    const double mn = m.dot(n);
    const Eigen::Vector3d j(-2.0 * (u.dot(rel) * mn + h * m.dot(u)), -2.0 * (v.dot(rel) * mn + h * m.dot(v)),
                            2.0 * mn);
    const double w = std::abs(res) <= o.robust_m ? 1.0 : o.robust_m / std::abs(res);  // Huber
    pass.h += w * j * j.transpose();
    pass.g += w * j * res;
    pass.sum_sq += res * res;
    pass.cost += huber(res, o.robust_m);
    ++pass.pairs;
  }
  pass.cost += static_cast<double>(echoes.size() - static_cast<std::size_t>(pass.pairs)) * huber(o.pair_m, o.robust_m);
  return pass;
}

}  // namespace

ReflectionFit fit_reflection_plane(const prefilter3d::PlaneRect& rect, std::span<const Eigen::Vector3f> behind,
                                   std::span<const Eigen::Vector3f> valid, const ReflectionFitOptions& o) {
  ReflectionFit out;
  out.rect = rect;
  if (static_cast<int>(behind.size()) < o.min_pairs || valid.empty()) return out;

  // An even subsample of the echoes, and how far a plane within the bounds can move them: 2 x the
  // offset, 2 x the angle x the lever from the centre.
  const std::size_t limit = static_cast<std::size_t>(std::max(o.max_points, 1));
  const std::size_t stride = (behind.size() + limit - 1) / limit;
  std::vector<Eigen::Vector3f> echoes;
  echoes.reserve(behind.size() / stride + 1);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
  float lever = 0.0f;
  for (std::size_t i = 0; i < behind.size(); i += stride) {
    echoes.push_back(behind[i]);
    const Eigen::Vector3f r = prefilter3d::reflect_across(rect, behind[i]);
    lo = lo.cwiseMin(r);
    hi = hi.cwiseMax(r);
    lever = std::max(lever, (behind[i] - rect.centre).norm());
  }
  const float reach = o.pair_m + 2.0f * o.max_offset_m + 2.0f * std::sin(o.max_angle_rad) * lever;
  lo.array() -= reach;
  hi.array() += reach;
  Surfaces surfaces(valid, lo, hi, o.normal_radius_m);
  if (surfaces.empty()) return out;

  Eigen::Vector3f n = rect.normal.normalized(), c = rect.centre;
  Pass pass = linearise(echoes, n, c, surfaces, o);
  out.rms_before_m = pass.rms();
  if (pass.pairs < o.min_pairs) return out;
  // Gauss-Newton with a trust region: the pairs are re-found after each step, so a step is
  // taken only where it lowers the robust cost (an echo losing its pair counts as one at the
  // gate), halved until it does; at most a quarter degree and 1 cm per step.
  for (int it = 0; it < o.iterations; ++it) {
    const Eigen::Matrix3d damped = pass.h + 1e-9 * Eigen::Matrix3d::Identity();
    Eigen::Vector3d step = damped.ldlt().solve(-pass.g);
    if (!step.allFinite()) break;
    constexpr double kMaxTurn = 0.0044, kMaxShift = 0.01;
    const double scale = std::min({1.0, kMaxTurn / std::max(step.head<2>().norm(), 1e-12),
                                   kMaxShift / std::max(std::abs(step.z()), 1e-12)});
    step *= scale;
    bool taken = false;
    for (int halving = 0; halving < 6 && !taken; ++halving, step *= 0.5) {
      const Eigen::Vector3f u = n.unitOrthogonal();
      const Eigen::Vector3f v = n.cross(u);
      const Eigen::Vector3f c_try = c + static_cast<float>(step.z()) * n;
      const Eigen::Vector3f n_try = (n + static_cast<float>(step.x()) * u + static_cast<float>(step.y()) * v).normalized();
      Pass trial = linearise(echoes, n_try, c_try, surfaces, o);
      if (trial.pairs >= o.min_pairs && trial.cost < pass.cost) {
        n = n_try;
        c = c_try;
        pass = std::move(trial);
        taken = true;
      }
    }
    if (!taken || (step.head<2>().norm() < 1e-6 && std::abs(step.z()) < 1e-5)) break;
  }
  out.pairs = pass.pairs;
  out.rms_after_m = pass.rms();
  out.angle_rad = std::acos(std::clamp(n.dot(rect.normal.normalized()), -1.0f, 1.0f));
  out.offset_m = n.dot(c - rect.centre);  // the new plane's shift at the old centre
  if (out.angle_rad > o.max_angle_rad || std::abs(out.offset_m) > o.max_offset_m || !(out.rms_after_m < out.rms_before_m)) {
    return out;
  }

  prefilter3d::PlaneRect r = rect;
  r.normal = n;
  r.centre = rect.centre - n.dot(rect.centre - c) * n;  // the old centre projected onto the new plane
  r.u = (rect.u - rect.u.dot(n) * n).normalized();
  r.v = (rect.v - rect.v.dot(n) * n - rect.v.dot(r.u) * r.u).normalized();
  out.rect = r;
  out.refined = true;
  return out;
}

}  // namespace refmap::pipeline::postfilter3d
