#include "pipeline/prefilter3d/votes3d.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace refmap::pipeline::prefilter3d {

IntensityFactorVote3 intensity_factor_vote(std::span<const IntensitySample3> surface,
                                           std::span<const IntensitySample3> behind,
                                           const PreFilter3dOptions& options) {
  return postfilter::intensity_factor(surface, behind, options.fall_off_exponent(), options.min_vote_points,
                                      options.intensity_factor_threshold);
}

VariationVote3 variation_vote(std::span<float> intensities, const PreFilter3dOptions& options) {
  VariationVote3 vote;
  vote.points = static_cast<int>(intensities.size());
  if (vote.points < options.min_vote_points) return vote;
  // eq. 6.18: the middle element, the mean of the two middle ones for an even count (the
  // prototype took it off by one).
  const std::size_t n = intensities.size();
  const auto upper = intensities.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(intensities.begin(), upper, intensities.end());
  float median = *upper;
  if (n % 2 == 0) median = 0.5f * (median + *std::max_element(intensities.begin(), upper));
  int near = 0;
  for (const float v : intensities) near += std::abs(v - median) <= options.variation_band * median;
  vote.median = median;
  vote.value = static_cast<float>(near) / static_cast<float>(n);
  vote.vote = vote.value >= options.variation_threshold ? Vote::kGlass : Vote::kMirror;
  return vote;
}

Eigen::Vector3f reflect_across(const PlaneRect& rect, const Eigen::Vector3f& p) {
  return p - 2.0f * rect.signed_distance(p) * rect.normal;
}

ViewedDirections::ViewedDirections()
    : cells_(static_cast<std::size_t>(kAzimuthCells) * kElevationCells, 0) {}

void ViewedDirections::clear(const Eigen::Vector3f& sensor) {
  sensor_ = sensor;
  std::fill(cells_.begin(), cells_.end(), 0);
}

std::pair<int, int> ViewedDirections::cell(const Eigen::Vector3f& point) const {
  constexpr float kPi = 3.14159265f;
  const Eigen::Vector3f d = point - sensor_;
  const float azimuth = std::atan2(d.y(), d.x());                          // [-pi, pi]
  const float elevation = std::atan2(d.z(), std::hypot(d.x(), d.y()));     // [-pi/2, pi/2]
  const int a = static_cast<int>((azimuth + kPi) / (2.0f * kPi) * kAzimuthCells);
  const int e = static_cast<int>((elevation + 0.5f * kPi) / kPi * kElevationCells);
  return {std::clamp(a, 0, kAzimuthCells - 1), std::clamp(e, 0, kElevationCells - 1)};
}

void ViewedDirections::add(const Eigen::Vector3f& point) {
  const auto [a, e] = cell(point);
  cells_[static_cast<std::size_t>(e * kAzimuthCells + a)] = 1;
}

bool ViewedDirections::seen(const Eigen::Vector3f& point) const {
  const auto [a, e] = cell(point);
  for (int de = -1; de <= 1; ++de) {
    const int row = e + de;
    if (row < 0 || row >= kElevationCells) continue;
    for (int da = -1; da <= 1; ++da) {
      const int column = (a + da + kAzimuthCells) % kAzimuthCells;  // azimuth wraps
      if (cells_[static_cast<std::size_t>(row * kAzimuthCells + column)]) return true;
    }
  }
  return false;
}

struct BackprojectionCheck::Impl {
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;
  PreFilter3dOptions options;
  Cloud::Ptr source{new Cloud};
  Cloud::Ptr target{new Cloud};
  Cloud aligned;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree{new pcl::search::KdTree<pcl::PointXYZ>};
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  pcl::Indices nn_index = pcl::Indices(1);
  std::vector<float> nn_distance = std::vector<float>(1);

  // Squared distance from p to the nearest target point.
  float nearest_sq(const pcl::PointXYZ& p) {
    return tree->nearestKSearch(p, 1, nn_index, nn_distance) > 0
               ? nn_distance[0]
               : std::numeric_limits<float>::infinity();
  }
};

BackprojectionCheck::BackprojectionCheck(const PreFilter3dOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->icp.setMaxCorrespondenceDistance(options.icp_max_correspondence_m);
  impl_->icp.setMaximumIterations(options.icp_max_iterations);
  // Converged once a step moves less than 1 mm (PCL compares the squared translation) or the
  // mean squared error changes by less than 1e-6 relative: the vote's gates are 0.6 m, 0.175 rad
  // and 0.1 m^2. At 1e-8 the ICP ran all its iterations sliding along the planes (the test
  // mirror: t 0.036 m after 50, 0.010 m at 1 mm) and was a third of the Pre-Filter's time.
  impl_->icp.setTransformationEpsilon(1e-6);
  impl_->icp.setEuclideanFitnessEpsilon(1e-6);
}

BackprojectionCheck::~BackprojectionCheck() = default;

BackprojectionVote3 BackprojectionCheck::run(const PlaneRect& rect,
                                             std::span<const Eigen::Vector3f> behind,
                                             std::span<const Eigen::Vector3f> valid,
                                             const ViewedDirections& viewed) {
  Impl& m = *impl_;
  const PreFilter3dOptions& o = m.options;
  BackprojectionVote3 vote;
  if (static_cast<int>(behind.size()) < o.icp_min_points) return vote;

  // Even subsample of the mirrored echoes (deterministic), and their bounding box.
  const std::size_t source_limit = static_cast<std::size_t>(o.icp_max_source_points);
  const std::size_t stride = (behind.size() + source_limit - 1) / source_limit;
  m.source->clear();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (std::size_t i = 0; i < behind.size(); i += stride) {
    const Eigen::Vector3f p = reflect_across(rect, behind[i]);
    m.source->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  vote.source_points = static_cast<int>(m.source->size());
  int observed = 0;
  for (const auto& p : *m.source) observed += viewed.seen({p.x, p.y, p.z});
  vote.observed_share = static_cast<float>(observed) / static_cast<float>(vote.source_points);
  if (vote.observed_share < o.icp_min_observed_share) return vote;  // abstain: a blind view

  // The valid echoes the mirrored ones could pair with: inside the box grown by the pairing
  // gate plus the largest accepted translation.
  const float margin = o.icp_max_correspondence_m + o.icp_max_translation_m;
  lo.array() -= margin;
  hi.array() += margin;
  std::size_t near_count = 0;
  for (const Eigen::Vector3f& p : valid) {
    near_count += (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
  const std::size_t target_limit = static_cast<std::size_t>(o.icp_max_target_points);
  const std::size_t target_stride = std::max<std::size_t>(1, (near_count + target_limit - 1) / target_limit);
  m.target->clear();
  std::size_t seen = 0;
  for (const Eigen::Vector3f& p : valid) {
    if (!((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all())) continue;
    if (seen++ % target_stride == 0) m.target->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  vote.target_points = static_cast<int>(m.target->size());

  // What a pane shows behind it is real where it is: mirrored, it matches nothing. Checked
  // before the ICP, which cannot run (and logs an error) without 3 correspondences.
  int pairable = 0;
  if (!m.target->empty()) {
    m.tree->setInputCloud(m.target);
    const float gate_sq = o.icp_max_correspondence_m * o.icp_max_correspondence_m;
    for (const auto& p : *m.source) pairable += m.nearest_sq(p) <= gate_sq;
  }
  if (pairable < 3) {
    vote.vote = Vote::kGlass;
    return vote;
  }

  m.icp.setSearchMethodTarget(m.tree, true);  // the tree over `target` built above
  m.icp.setInputSource(m.source);
  m.icp.setInputTarget(m.target);
  m.icp.align(m.aligned);
  vote.converged = m.icp.hasConverged();
  vote.transform = m.icp.getFinalTransformation();
  vote.translation_m = vote.transform.block<3, 1>(0, 3).norm();
  vote.rotation_rad =
      Eigen::AngleAxisf(Eigen::Matrix3f(vote.transform.block<3, 3>(0, 0))).angle();

  // PCL's fitness score (mean squared distance of the points paired within the gate) and the
  // share matched within icp_inlier_m, from the aligned points.
  const float gate_sq = o.icp_max_correspondence_m * o.icp_max_correspondence_m;
  const float inlier_sq = o.icp_inlier_m * o.icp_inlier_m;
  double sum_sq = 0.0;
  int paired = 0, matched = 0;
  for (const auto& p : m.aligned) {
    const float d = m.nearest_sq(p);
    if (d <= gate_sq) {
      sum_sq += d;
      ++paired;
    }
    matched += d <= inlier_sq;
  }
  vote.fitness = paired > 0 ? static_cast<float>(sum_sq / paired) : std::numeric_limits<float>::max();
  vote.matched_share = static_cast<float>(matched) / static_cast<float>(m.aligned.size());

  const bool mirror = vote.converged && vote.translation_m <= o.icp_max_translation_m &&
                      vote.rotation_rad <= o.icp_max_rotation_rad &&
                      vote.fitness <= o.icp_max_fitness &&
                      vote.matched_share >= o.icp_min_matched_share;
  vote.vote = mirror ? Vote::kMirror : Vote::kGlass;
  return vote;
}

}  // namespace refmap::pipeline::prefilter3d
