// The three votes of identifyReflectionType() (thesis Algorithm 12, eq. 6.6-6.8), each computed
// and reported on its own, and the majority that decides mirror / glass / unknown.
//
// Directions (derived from notes/physics.md, not from the thesis' inconsistent text):
//  1. intensity factor f = mean I(behind) / mean I(surface). A glass pane returns a weak surface
//     echo (most light passes) while the diffuse object behind it returns a strong one: f >> 1.
//     A mirror's surface echo is its specular peak (~2.5x white paper), what it shows comes back
//     after a second path and a reflectance < 1: f < 1. So f > threshold votes glass.
//  2. back-projection: mirrored across the line, what a mirror shows lands on real, directly
//     seen surfaces (other mirrors' own surfaces among them); a small converged transform votes
//     mirror. What lies behind glass is real where it is: its mirror image matches nothing, so
//     a failed or large transform votes glass.
//  3. intensity variation: behind a mirror the intensities vary strongly from beam to beam (the
//     echoes come from whatever it shows, at whatever distance); behind glass they stay near
//     their median (one diffuse surface). A share within the band at or above the threshold
//     votes glass. Raw intensities, median per scan.
#pragma once

#include <cmath>
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/line_fit.hpp"
#include "pipeline/postfilter/postfilter_options.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline::postfilter {

enum class ObjectKind : std::uint8_t { kUnknown = 0, kMirror = 1, kGlass = 2 };
enum class Vote : std::uint8_t { kAbstain = 0, kMirror = 1, kGlass = 2 };

constexpr const char* to_string(ObjectKind kind) {
  switch (kind) {
    case ObjectKind::kMirror:
      return "mirror";
    case ObjectKind::kGlass:
      return "glass";
    case ObjectKind::kUnknown:
      break;
  }
  return "unknown";
}
constexpr const char* to_string(Vote vote) {
  switch (vote) {
    case Vote::kMirror:
      return "mirror";
    case Vote::kGlass:
      return "glass";
    case Vote::kAbstain:
      break;
  }
  return "abstain";
}

// One echo's intensity and where it came from.
struct IntensitySample {
  float intensity = 0.0f;  // raw
  float range_m = 0.0f;    // from the sensor of its scan
  std::uint32_t scan = 0;  // any id, distinct per scan
};

struct IntensityFactorVote {
  Vote vote = Vote::kAbstain;
  float value = 0.0f;  // f
  float mean_behind = 0.0f, mean_surface = 0.0f;
  int behind_points = 0, surface_points = 0;
};

struct BackprojectionVote {
  Vote vote = Vote::kAbstain;
  float translation_m = 0.0f;  // of the converged transform
  float rotation_rad = 0.0f;
  float fitness = 0.0f;  // share of mirrored points matched within icp_inlier_m
  bool converged = false;
  int points = 0;         // mirrored points registered
  slam::Pose2 transform;  // valid <- mirrored, as the ICP left it
};

struct VariationVote {
  Vote vote = Vote::kAbstain;
  float value = 0.0f;  // share of behind intensities within the band around their scan's median
  int points = 0;
};

struct Votes {
  IntensityFactorVote intensity_factor;
  BackprojectionVote backprojection;
  VariationVote variation;
};

// Vote 1's arithmetic for any sample with `intensity` and `range_m` (2D and 3D alike; inline:
// the 3D Pre-Filter uses it without this library). f = mean behind / mean surface, intensities
// multiplied by range^p first (undoing the sensor's fall-off I ~ r^-p; p = 0: raw means);
// fewer than min_points on a side abstains. A ratio: the same for any intensity unit.
template <typename Sample>
IntensityFactorVote intensity_factor(std::span<const Sample> surface, std::span<const Sample> behind,
                                     float range_exponent, int min_points, float threshold) {
  const auto corrected = [range_exponent](const Sample& s) -> double {
    if (range_exponent == 0.0f) return s.intensity;
    if (range_exponent == 2.0f) return static_cast<double>(s.intensity) * s.range_m * s.range_m;
    return s.intensity * std::pow(static_cast<double>(s.range_m), static_cast<double>(range_exponent));
  };
  const auto mean = [&corrected](std::span<const Sample> samples) {
    double sum = 0.0;
    for (const Sample& s : samples) sum += corrected(s);
    return samples.empty() ? 0.0 : sum / static_cast<double>(samples.size());
  };
  IntensityFactorVote vote;
  vote.surface_points = static_cast<int>(surface.size());
  vote.behind_points = static_cast<int>(behind.size());
  vote.mean_surface = static_cast<float>(mean(surface));
  vote.mean_behind = static_cast<float>(mean(behind));
  if (vote.surface_points < min_points || vote.behind_points < min_points || !(vote.mean_surface > 0.0f)) {
    return vote;
  }
  vote.value = vote.mean_behind / vote.mean_surface;
  vote.vote = vote.value > threshold ? Vote::kGlass : Vote::kMirror;
  return vote;
}

// Vote 1 (meanIntensFactorCheck(), eq. 6.6, 6.7).
IntensityFactorVote intensity_factor_vote(std::span<const IntensitySample> surface,
                                          std::span<const IntensitySample> behind,
                                          const PostFilterOptions& options);

// Vote 2 (transformationCheck()): `behind` and `valid` in the world frame, `line` too.
BackprojectionVote backprojection_vote(const Line2& line, std::span<const Eigen::Vector2f> behind,
                                       std::span<const Eigen::Vector2f> valid,
                                       const PostFilterOptions& options);

// The back-projection's target for candidate `except` of `segments`: where light it reflected
// may end. That is every surface seen directly: the valid points and the other candidates' own
// surfaces, sampled every `spacing_m` (the valid cells' size). A specular surface returns an
// echo of its own near perpendicular incidence (notes/physics.md), so light one mirror sends onto
// another (a steel column's face onto the wall's cladding) may end on that one's surface, where
// no valid point is.
std::vector<Eigen::Vector2f> reflection_targets(std::span<const Eigen::Vector2f> valid,
                                                std::span<const LineSegment> segments,
                                                std::size_t except, float spacing_m);

// Vote 3: the median is taken per scan, since the level changes with the scanner's position
// (notes/physics.md) while the variation along the surface is what tells the two apart.
VariationVote variation_vote(std::span<const IntensitySample> behind,
                             const PostFilterOptions& options);

struct Decision {
  ObjectKind kind = ObjectKind::kUnknown;
  // (votes for the winner - votes against) / 3: 1 for 3:0, 2/3 for 2:0 with one abstention,
  // 1/3 for 2:1; 0 for unknown.
  float confidence = 0.0f;
};

// evaluateResults() (eqs. 6.8 and 6.19, 2D and 3D alike): a kind needs at least two of the
// three votes; otherwise unknown. Inline: the 3D Pre-Filter uses it without this library.
inline Decision majority(Vote intensity_factor, Vote backprojection, Vote variation) {
  int mirror = 0, glass = 0;
  for (const Vote v : {intensity_factor, backprojection, variation}) {
    mirror += v == Vote::kMirror;
    glass += v == Vote::kGlass;
  }
  if (mirror >= 2) return {ObjectKind::kMirror, static_cast<float>(mirror - glass) / 3.0f};
  if (glass >= 2) return {ObjectKind::kGlass, static_cast<float>(glass - mirror) / 3.0f};
  return {};
}

inline Decision decide(const Votes& votes) {
  return majority(votes.intensity_factor.vote, votes.backprojection.vote, votes.variation.vote);
}

}  // namespace refmap::pipeline::postfilter
