// Several line objects per scan: findLine() of the thesis with "multiline" on (section 6.1.2 C,
// Algorithm 9 line 6, appendix A.5.1): fit, split the inliers where they have a gap, remove
// them, repeat while enough points remain. Fixed capacity: no allocation per call.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>

#include "pipeline/laser_scan.hpp"
#include "pipeline/line_fit.hpp"
#include "pipeline/splitmix64.hpp"

namespace refmap::pipeline {

inline constexpr int kMaxLineObjects = 16;
inline constexpr int kMaxLinePoints = kMaxBeams * kMaxEchoesPerBeam;

struct LineExtractionOptions {
  RansacOptions ransac;
  int min_object_points = 10;  // inliers one object needs (after splitting at gaps)
  float max_gap_m = 0.3f;      // along-line gap (m) between neighbouring inliers that splits
  int max_objects = 8;         // <= kMaxLineObjects
};

struct LineSegments {
  int count = 0;
  std::array<LineSegment, kMaxLineObjects> items{};

  std::span<const LineSegment> view() const {
    return {items.data(), static_cast<std::size_t>(count)};
  }
};

class LineExtractor {
 public:
  explicit LineExtractor(const LineExtractionOptions& options) : options_(options) {}

  // Objects among `points` (at most kMaxLinePoints are used), strongest first. The draws come
  // from `rng` only, so equal inputs and seeds give equal results.
  LineSegments extract(std::span<const Eigen::Vector2f> points, SplitMix64& rng);

 private:
  LineExtractionOptions options_;
  std::array<Eigen::Vector2f, kMaxLinePoints> remaining_;  // not yet part of an object
  std::array<Eigen::Vector2f, kMaxLinePoints> inliers_;    // of the current line, sorted along it
};

}  // namespace refmap::pipeline
