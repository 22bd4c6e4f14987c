// Adapts refmap-sim's ray tracer to the SCIP server: one full scan per call, and its ground
// truth (with the sensor stamp it was sent with).
#pragma once

#include <span>

#include "tools/sim/raytracer.hpp"
#include "tools/sim/scip_steps.hpp"
#include "tools/sim/sensor_state.hpp"
#include "tools/sim/truth.hpp"

namespace refmap::sim {

class SimulatorRenderer final : public ScanRenderer {
 public:
  SimulatorRenderer(const Simulator& simulator, TruthWriter* truth)
      : simulator_(simulator), truth_(truth) {}

  void render(double scene_time_s, std::span<scip::StepEchoes> steps) override {
    simulator_.render_scan(scene_time_s, scan_);
    to_scip_steps(scan_, steps);
  }

  void stamped(std::uint32_t sensor_stamp_ms) override {
    if (truth_) truth_->append(scan_, sensor_stamp_ms);
  }

  double duration_s() const override { return simulator_.trajectory_duration(); }

 private:
  const Simulator& simulator_;
  TruthWriter* truth_;
  RenderedScan scan_;
};

}  // namespace refmap::sim
