// Adapts the 3D ray tracer to the SCIP server (tools/sim/sensor_state.hpp): the server serves 3D
// scans unchanged, one full scan per call, each with its ground truth and rig angle.
#pragma once

#include <algorithm>
#include <span>

#include "drivers/scip/reply.hpp"
#include "tools/sim/sensor_state.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/truth3d.hpp"

namespace refmap::sim3d {

// As sim::to_scip_steps: a beam without echo reports its error code, else its echoes nearest
// first.
inline void to_scip_steps(const RenderedScan3& scan, std::span<scip::StepEchoes> steps) {
  for (std::size_t i = 0; i < steps.size() && i < scan.beams.size(); ++i) {
    const RenderedBeam3& beam = scan.beams[i];
    scip::StepEchoes& out = steps[i];
    if (beam.echo_count == 0) {
      out.count = 1;
      out.echo[0] = {beam.error, 0};
      continue;
    }
    out.count = std::min<std::uint8_t>(beam.echo_count, scip::kMaxEchoes);
    for (std::size_t e = 0; e < out.count; ++e)
      out.echo[e] = {beam.echoes[e].range_mm, beam.echoes[e].intensity};
  }
}

class Simulator3dRenderer final : public sim::ScanRenderer {
 public:
  // `angle` drives the rig (ConstantRateRig from the scene's rpm, or the motor emulator's angle);
  // both references must outlive the renderer.
  Simulator3dRenderer(const Simulator3d& simulator, const RigAngle& angle, TruthWriter3d* truth)
      : simulator_(simulator), angle_(angle), truth_(truth) {}

  void render(double scene_time_s, std::span<scip::StepEchoes> steps) override {
    simulator_.render_scan(scene_time_s, angle_, scan_);
    to_scip_steps(scan_, steps);
  }

  void stamped(std::uint32_t sensor_stamp_ms) override {
    if (truth_) truth_->append(scan_, sensor_stamp_ms);
  }

  double duration_s() const override { return simulator_.trajectory_duration(); }

  const RenderedScan3& last_scan() const { return scan_; }

 private:
  const Simulator3d& simulator_;
  const RigAngle& angle_;
  TruthWriter3d* truth_;
  RenderedScan3 scan_;
};

}  // namespace refmap::sim3d
