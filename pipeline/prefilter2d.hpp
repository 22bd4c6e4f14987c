// The 2D Pre-Filter (thesis section 6.1.2, Algorithm 9): per scan, masks the echoes of
// transparent and specular surfaces ("surface") and of what appears behind them ("affected"),
// so that mapping gets only valid and surface points. It cannot classify mirror vs glass; the
// Post-Filter (issue 6) does, from the held-back points.
//
// Frame: sensor frame (x forward, y left), the sensor at the origin; metres, radians.
#pragma once

#include <Eigen/Core>
#include <array>

#include "pipeline/laser_scan.hpp"
#include "pipeline/line_extraction.hpp"
#include "pipeline/masked_scan.hpp"
#include "pipeline/prefilter2d_options.hpp"

namespace refmap::pipeline {

// A masked scan's header from its laser scan (beam count capped at kMaxBeams), with no echo,
// point or object yet: `out` is a reused buffer.
void copy_scan_header(const LaserScan& scan, MaskedScan& out);

// One instance per stage thread: it owns the scratch buffers of findLine() (no locks).
class Prefilter2D {
 public:
  // `options` must pass validate() (the configuration layer checks once, at load).
  explicit Prefilter2D(const PrefilterOptions& options);

  // Algorithm 9 on one scan; overwrites all of `out`. Deterministic in (options, scan): the
  // RANSAC stream is re-seeded from scan.sequence. No allocation.
  void filter(const LaserScan& scan, MaskedScan& out);

  const PrefilterOptions& options() const { return options_; }

 private:
  PrefilterOptions options_;
  LineExtractor extractor_;
  std::array<Eigen::Vector2f, kMaxScanPoints> surface_points_;  // scratch for findLine()
};

// Baseline for "--filters off": the scanner's first echo of each beam inside
// [range_min_m, range_max_m], all valid, no objects, nothing held back.
void mask_unfiltered(const LaserScan& scan, float range_min_m, float range_max_m, MaskedScan& out);

}  // namespace refmap::pipeline
