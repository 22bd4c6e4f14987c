// Sweeps of a bundled 3D scene, rendered in-process by the real simulator (tools/sim/world3d,
// the scene's noise and seed) and assembled by the real SweepAssembler. The rig angle comes from
// the scene's constant-rate rig sampled every 20 ms (what the motor poll gives); the robot pose
// is the scene's truth trajectory (the 3D Post-Filter's tests are about classification and map
// edits, not localisation: the daemon uses the 2D SLAM pose there).
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/laser_scan.hpp"
#include "pipeline/sweep/rig_angle_track.hpp"
#include "pipeline/sweep/sweep_assembler.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/rig.hpp"
#include "tools/sim/world3d/scene3d.hpp"
#include "tests/support/rig_extrinsics.hpp"

namespace refmap::pipeline::postfilter3d::testing {

inline std::filesystem::path bundled_scene(const std::string& name) {
  return std::filesystem::path(REFMAP_SOURCE_DIR) / "config" / "scenes" / (name + ".yaml");
}

// The scene's truth trajectory as the sweep assembler's pose source (host time = scene time).
class TruthPoses final : public sweep::RobotPoseSource {
 public:
  explicit TruthPoses(const sim3d::Scene3d& scene) : trajectory_(scene.trajectory) {}
  std::optional<slam::Pose2> pose_at(std::int64_t host_time_ns) const override {
    const sim::Pose2 p = trajectory_.pose_at(static_cast<double>(host_time_ns) * 1e-9);
    return slam::Pose2{p.x, p.y, p.yaw};
  }

 private:
  sim3d::Trajectory trajectory_;
};

using refmap::testing::extrinsics_of;

struct SceneSweeps {
  sim3d::Scene3d scene;
  std::vector<sweep::Sweep> sweeps;  // complete half turns only, in time order
};

// Renders the whole trajectory (or up to `until_s`), scan by scan, and keeps every sweep that
// covers a full half turn (the first and the last, cut by the trajectory's ends, are dropped).
inline SceneSweeps render_sweeps(sim3d::Scene3d scene, double until_s = -1.0);

inline SceneSweeps render_scene_sweeps(const std::string& name, double until_s = -1.0) {
  return render_sweeps(sim3d::load_scene3d(bundled_scene(name)), until_s);
}

// The scene's trajectory with its last pose held `extra_s` longer (room-mirror-3d's stand in front
// of the second mirror ends 2 s into its half turn).
inline void hold_last_pose(sim3d::Scene3d& scene, double extra_s) {
  std::vector<sim::TimedPose> poses(scene.trajectory.poses().begin(), scene.trajectory.poses().end());
  poses.push_back({poses.back().t + extra_s, poses.back().pose});
  scene.trajectory = sim3d::Trajectory(std::move(poses));
}

inline SceneSweeps render_sweeps(sim3d::Scene3d scene, double until_s) {
  SceneSweeps out;
  out.scene = std::move(scene);
  const sim3d::Simulator3d simulator(out.scene);
  const sim3d::ConstantRateRig rig(out.scene.rig);
  const sim::ScannerConfig& sc = out.scene.scanner;
  const double end_s = until_s > 0.0 ? until_s : simulator.trajectory_duration();

  sweep::RigAngleTrack track(4096);
  for (double t = 0.0; t <= end_s + 0.1; t += 0.02) {
    track.add({static_cast<std::int64_t>(std::llround(t * 1e9)), rig.angle_at(t)});
  }
  const TruthPoses poses(out.scene);
  std::vector<sweep::Sweep> all;
  sweep::SweepAssembler assembler({}, extrinsics_of(out.scene),
                                  [&](const sweep::Sweep& s) { all.push_back(s); });
  sim3d::RenderedScan3 rendered;
  LaserScan scan;
  std::uint64_t sequence = 0;
  for (double t = 0.0; t + sc.scan_period_s <= end_s; t += sc.scan_period_s) {
    simulator.render_scan(t, rig, rendered);
    scan = LaserScan{};
    scan.sequence = sequence++;
    scan.host_time_ns = static_cast<std::int64_t>(std::llround((t + sc.step_time(rendered.first_step)) * 1e9));
    scan.beam_time_increment_s = sc.scan_period_s / static_cast<double>(sc.ares);
    scan.angle_min_rad = static_cast<float>(sc.step_angle(rendered.first_step));
    scan.angle_increment_rad = static_cast<float>(2.0 * 3.14159265358979323846 / static_cast<double>(sc.ares));
    scan.beam_count = std::min<int>(static_cast<int>(rendered.beams.size()), kMaxBeams);
    for (int b = 0; b < scan.beam_count; ++b) {
      const auto& beam = rendered.beams[static_cast<std::size_t>(b)];
      const int n = std::min<int>(beam.echo_count, kMaxEchoesPerBeam);
      scan.echo_count[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(n);
      for (int e = 0; e < n; ++e) {
        const auto& echo = beam.echoes[static_cast<std::size_t>(e)];
        scan.echoes[static_cast<std::size_t>(b)][static_cast<std::size_t>(e)] = {
            static_cast<float>(echo.range_mm) * 1e-3f, static_cast<float>(echo.intensity)};
      }
    }
    assembler.add(scan, track, poses);
  }
  assembler.flush();
  // A complete half turn spans nearly pi of rig angle.
  for (sweep::Sweep& s : all) {
    if (s.lines >= 20) out.sweeps.push_back(std::move(s));
  }
  return out;
}

}  // namespace refmap::pipeline::postfilter3d::testing
