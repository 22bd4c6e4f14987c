#include "tools/sim/world3d/motor_rig_angle.hpp"

#include <utility>

namespace refmap::sim3d {

MotorRigAngle::MotorRigAngle(std::function<double()> read_shaft_angle, double start_angle_rad)
    : read_(std::move(read_shaft_angle)), start_(start_angle_rad) {}

void MotorRigAngle::begin_scan(double scan_start_s) {
  const double angle = start_ + read_();
  if (count_ > 0 && scan_start_s < newest().t) count_ = 0;  // scene time restarted
  if (count_ > 0 && scan_start_s == newest().t) {
    ring_[(head_ + kWindow - 1) % kWindow].angle = angle;  // held: the rig still turns
    return;
  }
  ring_[head_] = {scan_start_s, angle};
  head_ = (head_ + 1) % kWindow;
  if (count_ < kWindow) ++count_;
  if (count_ < 2) {
    rate_ = 0.0;
    return;
  }
  rate_ = (newest().angle - oldest().angle) / (newest().t - oldest().t);
}

double MotorRigAngle::angle_at(double scene_time_s) const {
  if (count_ == 0) return start_ + read_();
  const Sample& last = newest();
  return last.angle + rate_ * (scene_time_s - last.t);
}

}  // namespace refmap::sim3d
