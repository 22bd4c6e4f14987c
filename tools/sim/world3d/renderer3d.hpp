// Adapts the 3D ray tracer to the SCIP server (tools/sim/sensor_state.hpp): the server serves 3D
// scans unchanged, one full scan per call, each with its ground truth and rig angle.
#pragma once

#include <span>

#include "tools/sim/scip_steps.hpp"
#include "tools/sim/sensor_state.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/truth3d.hpp"

namespace refmap::sim3d {

using sim::to_scip_steps;  // 2D and 3D scans alike

class Simulator3dRenderer final : public sim::ScanRenderer {
 public:
  // `angle` drives the rig (ConstantRateRig from the scene's rpm, or the motor emulator's angle);
  // both references must outlive the renderer.
  Simulator3dRenderer(const Simulator3d& simulator, const RigAngle& angle, TruthWriter3d* truth)
      : simulator_(simulator), angle_(angle), truth_(truth) {}
  // A rig angle sampled as the scene runs (MotorRigAngle): told each scan's start first.
  Simulator3dRenderer(const Simulator3d& simulator, SampledRigAngle& angle, TruthWriter3d* truth)
      : simulator_(simulator), angle_(angle), sampled_(&angle), truth_(truth) {}

  void render(double scene_time_s, std::span<scip::StepEchoes> steps) override {
    if (sampled_) sampled_->begin_scan(scene_time_s);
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
  SampledRigAngle* sampled_ = nullptr;
  TruthWriter3d* truth_;
  RenderedScan3 scan_;
};

}  // namespace refmap::sim3d
