// 3D multi-echo ray tracer of the spun UTM-30LX-EW: the 2D tracer's physics (thesis eq. 7.4,
// 7.5; docs/scene-format.md, "Physics") on planar polygons, with every beam a 3D ray from the
// robot pose and rig angle at its own instant (docs/simulator-3d.md).
#pragma once

#include <vector>

#include "tools/sim/beam_tracer.hpp"
#include "tools/sim/echo.hpp"
#include "tools/sim/world3d/polygon_bvh.hpp"
#include "tools/sim/world3d/rig.hpp"
#include "tools/sim/world3d/scene3d.hpp"

namespace refmap::sim3d {

using sim::EchoLabel;
using sim::kErrorNone;
using sim::kErrorNoObject;
using sim::kErrorTooNear;
using sim::kMaxIntensity;
using sim::kNoObject;
using sim::kSelfObject;
using sim::ScanOptions;

using Echo3 = sim::BasicEcho<Vec3>;
using RenderedBeam3 = sim::BasicRenderedBeam<Vec3>;

// A rendered scan (robot poses at step 0 and the last step) with the rig angle at both.
struct RenderedScan3 : sim::BasicRenderedScan<Vec3> {
  double start_rig_angle = 0.0;  // rad, unwrapped, at step 0
  double end_rig_angle = 0.0;    // rad, at the last rendered step
};

class Simulator3d {
 public:
  explicit Simulator3d(Scene3d scene);

  // Renders one scan starting (step 0) at scene time t. Beam s is cast from the robot pose and
  // the rig angle at t + s * scan_period / ARES. `out` is resized on first use and reused without
  // allocating. Noise depends only on (seed, start time in us, step). Throws std::out_of_range for
  // steps outside [AMIN, AMAX] or first > last.
  void render_scan(double scan_start_time_s, const RigAngle& angle, const ScanOptions& options,
                   RenderedScan3& out) const;
  void render_scan(double scan_start_time_s, const RigAngle& angle, RenderedScan3& out) const {
    render_scan(scan_start_time_s, angle, ScanOptions{}, out);
  }
  RenderedBeam3 render_beam(double scan_start_time_s, const RigAngle& angle, int step) const;

  // The ray of a step at scene time t for the given rig angle (what render_scan casts).
  Ray3 beam_ray(double t_s, double rig_angle, int step) const;

  sim::Pose2 pose_at(double t_s) const { return scene_.trajectory.pose_at(t_s); }
  double trajectory_duration() const { return scene_.trajectory.duration(); }
  const Scene3d& scene() const { return scene_; }
  const PolygonBvh& bvh() const { return bvh_; }

 private:
  void render_beam_into(double scan_start_time_s, const RigAngle& angle, int step,
                        RenderedBeam3& out) const;

  Scene3d scene_;
  RigGeometry rig_;
  PolygonBvh bvh_;
  std::vector<sim::MaterialTerms> terms_;
  std::vector<double> step_angle_;  // indexed by step - AMIN
};

}  // namespace refmap::sim3d
