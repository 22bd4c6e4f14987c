// 2D multi-echo ray tracer of the simulated UTM-30LX-EW: mirrors, glass, metal, mixed pixels,
// noise, and beam timing across the 25 ms scan (docs/scene-format.md, "Physics").
#pragma once

#include <vector>

#include "tools/sim/beam_tracer.hpp"
#include "tools/sim/echo.hpp"
#include "tools/sim/geometry.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/segment_grid.hpp"

namespace refmap::sim {

using Echo = BasicEcho<Vec2>;
using RenderedBeam = BasicRenderedBeam<Vec2>;
using RenderedScan = BasicRenderedScan<Vec2>;  // start/end pose: world <- scanner

class Simulator {
 public:
  explicit Simulator(Scene scene);

  // Renders one scan starting (step 0) at scene time scan_start_time_s. Beam s is cast from the
  // pose at scan_start_time_s + s * scan_period / ARES. `out` is resized on first use and reused
  // afterwards without allocating. The noise of a beam depends only on (seed, start time in us,
  // step), so a sub-range renders exactly the same beams as the full scan.
  // Throws std::out_of_range for steps outside [AMIN, AMAX] or first > last.
  void render_scan(double scan_start_time_s, const ScanOptions& options, RenderedScan& out) const;
  void render_scan(double scan_start_time_s, RenderedScan& out) const {
    render_scan(scan_start_time_s, ScanOptions{}, out);
  }

  // One beam of a scan, as render_scan would produce it.
  RenderedBeam render_beam(double scan_start_time_s, int step) const;

  Pose2 pose_at(double t_s) const { return scene_.trajectory.pose_at(t_s); }
  double trajectory_duration() const { return scene_.trajectory.duration(); }
  const Scene& scene() const { return scene_; }
  const SegmentGrid& grid() const { return grid_; }

 private:
  void render_beam_into(double scan_start_time_s, int step, RenderedBeam& out) const;

  Scene scene_;
  SegmentGrid grid_;
  std::vector<MaterialTerms> terms_;
  std::vector<Vec2> step_dir_;  // (cos, sin) of the step angle, indexed by step - AMIN
};

}  // namespace refmap::sim
