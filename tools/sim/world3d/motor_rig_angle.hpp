// The rig angle of a rig driven by a motor that runs on host time (refmap-sim's Dynamixel
// emulator, docs/simulator-3d.md, "Driven by the motor emulator"): the motor's shaft angle is
// sampled once per scan, when the scan is rendered, and taken as the rig angle at the scan's
// start; beams later in the scan are extrapolated at the rate of the last few samples. A stalled
// or unplugged motor (its watchdog stops the shaft) therefore stops the rig.
#pragma once

#include <array>
#include <cstddef>
#include <functional>

#include "tools/sim/world3d/rig.hpp"

namespace refmap::sim3d {

class MotorRigAngle final : public SampledRigAngle {
 public:
  // read_shaft_angle: the motor's shaft angle now (rad, unwrapped), e.g.
  // PtyMotorServer::angle_rad; called once per scan, must be cheap and lock-free. The rig angle
  // is start_angle_rad + the shaft angle (the shaft's zero is the rig's start angle).
  MotorRigAngle(std::function<double()> read_shaft_angle, double start_angle_rad);

  // A scan starting at scene time t is about to be rendered: samples the shaft for t. An earlier
  // t (a new session or --loop: scene time restarts) forgets the history; the same t (the
  // trajectory's end held) updates the last sample.
  void begin_scan(double scan_start_s) override;
  // Linear from the last sample at the rate over the window; before any sample, the shaft now.
  double angle_at(double scene_time_s) const override;

  // Rate over the window (rad per scene second; 0 until two samples).
  double rate_radps() const { return rate_; }

 private:
  struct Sample {
    double t = 0.0;
    double angle = 0.0;
  };
  static constexpr std::size_t kWindow = 4;  // 100 ms of scans: smooths host-timing jitter

  const Sample& newest() const { return ring_[(head_ + kWindow - 1) % kWindow]; }
  const Sample& oldest() const { return ring_[(head_ + kWindow - count_) % kWindow]; }

  std::function<double()> read_;
  double start_;
  std::array<Sample, kWindow> ring_{};
  std::size_t head_ = 0;   // where the next sample goes
  std::size_t count_ = 0;  // samples held, <= kWindow
  double rate_ = 0.0;
};

}  // namespace refmap::sim3d
