// The three votes of analyzeObjectType() (thesis Algorithm 16, 17) for one object of one sweep,
// each computed and reported on its own, and the majority (eq. 6.19). Directions and names as
// the 2D Post-Filter's (pipeline/postfilter/votes.hpp, derived from notes/physics.md): the
// intensity factor and the variation vote glass when high, the back-projection votes mirror
// when what the object shows lands on directly seen surfaces.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "pipeline/postfilter/votes.hpp"  // Vote, ObjectKind (header-only enums)
#include "pipeline/prefilter3d/plane_geometry.hpp"
#include "pipeline/prefilter3d/prefilter3d_options.hpp"

namespace refmap::pipeline::prefilter3d {

using postfilter::ObjectKind;
using postfilter::Vote;

// One echo's intensity and its range from the sensor.
struct IntensitySample3 {
  float intensity = 0.0f;  // raw
  float range_m = 0.0f;
};

// f = mean behind / mean surface, the means range-corrected when the option says so.
using IntensityFactorVote3 = postfilter::IntensityFactorVote;

struct BackprojectionVote3 {
  Vote vote = Vote::kAbstain;
  // Share of the mirrored points in directions (from the sensor) the sweep saw at all; below
  // icp_min_observed_share the vote abstains: the mirror shows what lies in the rig's blind
  // cone (or outside the field of view), so no valid echo can confirm or refute it.
  float observed_share = 0.0f;
  bool converged = false;     // PCL's hasConverged()
  float fitness = 0.0f;       // PCL's fitness score: mean squared distance of the matched points (m^2)
  float matched_share = 0.0f; // mirrored points within icp_inlier_m of a valid point afterwards
  float translation_m = 0.0f; // of the final transform
  float rotation_rad = 0.0f;  // its rotation angle
  int source_points = 0;      // mirrored behind echoes registered
  int target_points = 0;      // valid echoes near them
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();  // valid <- mirrored
};

struct VariationVote3 {
  Vote vote = Vote::kAbstain;
  float value = 0.0f;   // share within the band around the median
  float median = 0.0f;  // raw intensity
  int points = 0;
};

struct Votes3 {
  IntensityFactorVote3 intensity_factor;
  BackprojectionVote3 backprojection;
  VariationVote3 variation;
};

// Vote 1, meanIntensFactorCheck() (eq. 6.16, 6.17).
IntensityFactorVote3 intensity_factor_vote(std::span<const IntensitySample3> surface,
                                           std::span<const IntensitySample3> behind,
                                           const PreFilter3dOptions& options);

// Vote 3, intensVariationCheck() (Algorithm 17): the median of all behind echoes of the sweep
// (one sweep is one view, as one scan is in 2D). `scratch` is reordered.
VariationVote3 variation_vote(std::span<float> scratch_intensities,
                              const PreFilter3dOptions& options);

// The point mirrored across the plane of `rect`.
Eigen::Vector3f reflect_across(const PlaneRect& rect, const Eigen::Vector3f& p);

// The directions from the sensor in which a sweep has echoes: 2 deg cells of azimuth and
// elevation (the lines of a half turn at 10 rpm are 1.5 deg apart), a cell and its neighbours.
class ViewedDirections {
 public:
  ViewedDirections();
  void clear(const Eigen::Vector3f& sensor);
  void add(const Eigen::Vector3f& point);
  bool seen(const Eigen::Vector3f& point) const;  // the direction of `point`, or a neighbour's

 private:
  static constexpr int kAzimuthCells = 180, kElevationCells = 90;
  std::pair<int, int> cell(const Eigen::Vector3f& point) const;
  Eigen::Vector3f sensor_{0.0f, 0.0f, 0.0f};
  std::vector<std::uint8_t> cells_;
};

// Vote 2, transformationCheck(): mirrors the behind echoes across the plane and registers them
// to the valid ones with PCL's IterativeClosestPoint. Keeps its PCL clouds between calls.
class BackprojectionCheck {
 public:
  explicit BackprojectionCheck(const PreFilter3dOptions& options);
  ~BackprojectionCheck();
  BackprojectionCheck(const BackprojectionCheck&) = delete;
  BackprojectionCheck& operator=(const BackprojectionCheck&) = delete;

  // `behind` and `valid` in the world frame; `valid` may be all valid echoes of the sweep: only
  // those within icp_max_correspondence_m of the mirrored points' bounding box are used.
  // `viewed`: the sweep's directions with echoes, from its origin.
  BackprojectionVote3 run(const PlaneRect& rect, std::span<const Eigen::Vector3f> behind,
                          std::span<const Eigen::Vector3f> valid, const ViewedDirections& viewed);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// evaluateResults() (eq. 6.19): the 2D Post-Filter's majority rule, with one addition for a view
// the back-projection cannot judge (it abstained because the mirrored points lie where the
// sweeps saw nothing, e.g. a mirror facing the rig shows the rig's blind cone): when the two
// intensity votes then disagree, the intensity factor decides if it is clear of its threshold
// by `blind_factor_ratio` (f <= threshold / ratio: mirror, f >= threshold * ratio: glass).
// Why the factor: it compares the surface's own echo with what lies behind, which a mirror
// (specular peak, second path) and a pane (weak echo, diffuse wall behind) set far apart
// (notes/physics.md); the variation measures what the mirror happens to show, and a mirror
// showing one uniform wall looks like glass (the thesis' own mirror scored 38 % against its
// 40 % threshold). Confidence 1/3, as a 2:1 majority. ratio 0 turns the rule off.
using postfilter::Decision;
inline Decision decide(const Votes3& votes, float factor_threshold = 1.0f, float blind_factor_ratio = 0.0f) {
  Decision d = postfilter::majority(votes.intensity_factor.vote, votes.backprojection.vote, votes.variation.vote);
  if (d.kind != ObjectKind::kUnknown || blind_factor_ratio <= 0.0f) return d;
  if (votes.backprojection.vote != Vote::kAbstain || votes.intensity_factor.vote == Vote::kAbstain ||
      votes.variation.vote == Vote::kAbstain || votes.backprojection.source_points == 0) {
    return d;  // only a blind view (enough behind echoes, none checkable) with a 1:1 split
  }
  const float f = votes.intensity_factor.value;
  if (f <= factor_threshold / blind_factor_ratio) return {ObjectKind::kMirror, 1.0f / 3.0f};
  if (f >= factor_threshold * blind_factor_ratio) return {ObjectKind::kGlass, 1.0f / 3.0f};
  return d;
}
inline Decision decide(const Votes3& votes, const PreFilter3dOptions& options) {
  return decide(votes, options.intensity_factor_threshold, options.blind_factor_ratio);
}

}  // namespace refmap::pipeline::prefilter3d
