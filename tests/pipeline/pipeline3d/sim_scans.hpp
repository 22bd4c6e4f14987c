// SCIP scans of a bundled 3D scene, rendered in-process by the real simulator
// (tools/sim/world3d): what refmap-sim would send for the scene with its constant-rate rig,
// with deterministic host times (scene time) and sensor stamps, and the truth beside them.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/scip/client.hpp"
#include "drivers/scip/reply.hpp"
#include "pipeline/sweep/sweep_assembler.hpp"
#include "tools/sim/scip_steps.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/rig.hpp"
#include "tools/sim/world3d/scene3d.hpp"
#include "tests/support/rig_extrinsics.hpp"

namespace refmap::pipeline::testing {

inline std::filesystem::path scene_path(const std::string& name) {
  return std::filesystem::path(REFMAP_SOURCE_DIR) / "config" / "scenes" / (name + ".yaml");
}

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The bundled scene with its trajectory replaced (e.g. one standing pose off the room's
// symmetry axis).
inline sim3d::Scene3d scene_with_trajectory(const std::string& name, const std::string& trajectory_yaml) {
  std::string text = read_text(scene_path(name));
  text = text.substr(0, text.find("\ntrajectory:")) + "\n" + trajectory_yaml;
  return sim3d::parse_scene3d(text, name + "-test.yaml");
}

using refmap::testing::extrinsics_of;

struct RenderedTimedScan {
  scip::Scan scan;
  std::int64_t host_time_ns = 0;
  std::uint64_t sensor_time_ms = 0;
  double t_s = 0.0;                 // scene time of step 0
  double start_rig_angle = 0.0;     // truth (rad)
  double end_rig_angle = 0.0;
  scip::TimedScan timed() const {
    return scip::TimedScan{scan, host_time_ns, sensor_time_ms, static_cast<std::uint32_t>(sensor_time_ms & 0xFFFFFF)};
  }
};

// Scan k starts at scene time k * scan_period; its sensor stamp is first_stamp_ms + 25 k.
class SimScans {
 public:
  explicit SimScans(sim3d::Scene3d scene, std::uint64_t first_stamp_ms = 5000)
      : scene_(std::move(scene)), simulator_(scene_), rig_(scene_.rig), first_stamp_ms_(first_stamp_ms) {}

  const sim3d::Scene3d& scene() const { return scene_; }
  const sim3d::Simulator3d& simulator() const { return simulator_; }
  const sim3d::ConstantRateRig& rig() const { return rig_; }
  double period() const { return scene_.scanner.scan_period_s; }

  void render(int k, RenderedTimedScan& out) {
    const double t = k * period();
    simulator_.render_scan(t, rig_, rendered_);
    const sim::ScannerConfig& sc = scene_.scanner;
    out.scan.echo.kind = scip::Measurement::NE;
    out.scan.echo.start_step = rendered_.first_step;
    out.scan.echo.end_step = rendered_.first_step + static_cast<int>(rendered_.beams.size()) - 1;
    out.scan.echo.cluster = 1;
    out.scan.timestamp_ms = static_cast<std::uint32_t>((first_stamp_ms_ + 25 * static_cast<std::uint64_t>(k)) & 0xFFFFFF);
    out.scan.steps.resize(rendered_.beams.size());
    sim::to_scip_steps(rendered_, std::span<scip::StepEchoes>(out.scan.steps));
    out.t_s = t;
    out.host_time_ns = static_cast<std::int64_t>(std::llround((t + sc.step_time(rendered_.first_step)) * 1e9));
    out.sensor_time_ms = first_stamp_ms_ + 25 * static_cast<std::uint64_t>(k);
    out.start_rig_angle = rendered_.start_rig_angle;
    out.end_rig_angle = rendered_.end_rig_angle;
  }

  // Renders scans [first, last) and hands each to the sink.
  void feed(scip::ScanSink& sink, int first, int last) {
    RenderedTimedScan scan;
    for (int k = first; k < last; ++k) {
      render(k, scan);
      sink.on_scan(scan.timed());
    }
  }

 private:
  sim3d::Scene3d scene_;
  sim3d::Simulator3d simulator_;
  sim3d::ConstantRateRig rig_;
  std::uint64_t first_stamp_ms_;
  sim3d::RenderedScan3 rendered_;
};

}  // namespace refmap::pipeline::testing
