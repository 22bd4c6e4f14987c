// findLine() over the whole history (thesis Algorithm 11 line 3): sequential RANSAC with a
// total-least-squares refit on the surface points of all scans (world frame), inliers split
// where they have a gap (different objects), collinear pieces that overlap or nearly touch
// merged (the same object seen from different places), end points from the extreme inliers
// projected onto the line.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/line_fit.hpp"
#include "pipeline/postfilter/postfilter_options.hpp"

namespace refmap::pipeline::postfilter {

// A surface point of the history and the scan it came from (any id; distinct per scan).
struct SurfaceSample {
  Eigen::Vector2f point{0.0f, 0.0f};  // world frame
  std::uint32_t scan = 0;
};

struct FittedObject {
  LineSegment segment;                 // world frame
  std::vector<std::uint32_t> samples;  // indices into the fitted samples, ascending
  int supporting_scans = 0;            // distinct SurfaceSample::scan among them
};

// True when a and b are the same object: lines within merge_angle_rad, each one's end points
// within plane_epsilon_m of the other's line, and along the line overlapping or closer than
// corner_gap_m (thres_mirrorcorner).
bool same_object(const LineSegment& a, const LineSegment& b, const PostFilterOptions& options);

// True when `part` lies on `whole`: both its end points within plane_epsilon_m of whole's line
// and, along it, within whole stretched by corner_gap_m. A short fit on a long line passes this
// where same_object's symmetric test fails (its own line tilts off over the other's length).
bool lies_on(const LineSegment& part, const LineSegment& whole, const PostFilterOptions& options);

// Objects among `samples`, strongest first. Deterministic in (samples in their order, options).
std::vector<FittedObject> fit_objects(std::span<const SurfaceSample> samples,
                                      const PostFilterOptions& options);

}  // namespace refmap::pipeline::postfilter
