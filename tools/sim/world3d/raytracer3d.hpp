// 3D multi-echo ray tracer of the spun UTM-30LX-EW: the 2D tracer's physics (thesis eq. 7.4,
// 7.5; docs/scene-format.md, "Physics") on planar polygons, with every beam a 3D ray from the
// robot pose and rig angle at its own instant (docs/simulator-3d.md).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tools/sim/raytracer.hpp"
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

struct Echo3 {
  std::uint32_t range_mm = 0;   // along the original beam direction, total folded path
  std::uint32_t intensity = 0;  // raw, 0..kMaxIntensity
  EchoLabel label = EchoLabel::real_surface;
  std::uint32_t object = kNoObject;  // index into Scene3d::objects, or kSelfObject
  Vec3 true_point;                   // world position of the surface point that echoed (m)
};

struct RenderedBeam3 {
  std::uint8_t echo_count = 0;      // 0..3, echoes sorted by range
  std::uint8_t error = kErrorNone;  // SCIP error code when echo_count == 0
  std::array<Echo3, 3> echoes{};
};

struct RenderedScan3 {
  double start_time_s = 0.0;     // scene time of step 0
  sim::Pose2 start_pose;         // robot pose at step 0
  double start_rig_angle = 0.0;  // rad, unwrapped, at step 0
  double end_time_s = 0.0;       // scene time of the last rendered step
  sim::Pose2 end_pose;
  double end_rig_angle = 0.0;
  int first_step = 0;
  int last_step = -1;
  std::vector<RenderedBeam3> beams;  // beams[i] is step first_step + i

  const RenderedBeam3& at_step(int step) const {
    return beams[static_cast<std::size_t>(step - first_step)];
  }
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
  std::vector<sim::detail::MaterialTerms> terms_;
  std::vector<double> step_angle_;  // indexed by step - AMIN
};

}  // namespace refmap::sim3d
