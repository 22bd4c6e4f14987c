// The spinning rig: where its angle comes from (a constant rpm, or later the motor emulator's
// measured angle) and how a scanner beam becomes a 3D ray in the world (docs/simulator-3d.md,
// "Rig geometry").
#pragma once

#include <cmath>
#include <functional>
#include <numbers>
#include <utility>

#include "tools/sim/geometry.hpp"
#include "tools/sim/world3d/geometry3.hpp"
#include "tools/sim/world3d/scene3d.hpp"

namespace refmap::sim3d {

// The rig angle (rad, unwrapped: it keeps counting across turns) at a scene time (s).
class RigAngle {
 public:
  virtual ~RigAngle() = default;
  virtual double angle_at(double scene_time_s) const = 0;
};

// A rig turning at constant speed: angle(t) = start + rpm * 2 pi / 60 * t.
class ConstantRateRig final : public RigAngle {
 public:
  ConstantRateRig(double rpm, double start_angle_rad)
      : rate_(rpm * 2.0 * std::numbers::pi / 60.0), start_(start_angle_rad) {}
  explicit ConstantRateRig(const RigConfig& rig) : ConstantRateRig(rig.rpm, rig.start_angle) {}
  double angle_at(double t) const override { return start_ + rate_ * t; }
  double rate_radps() const { return rate_; }

 private:
  double rate_;
  double start_;
};

// Any callable, e.g. an adapter that reads the motor emulator's angle for a scene time.
class FunctionRigAngle final : public RigAngle {
 public:
  explicit FunctionRigAngle(std::function<double(double)> angle) : angle_(std::move(angle)) {}
  double angle_at(double t) const override { return angle_(t); }

 private:
  std::function<double(double)> angle_;
};

// A rig angle fed as the scene runs (e.g. from the motor emulator): the renderer tells it each
// scan's start before rendering the scan.
class SampledRigAngle : public RigAngle {
 public:
  virtual void begin_scan(double scan_start_s) = 0;
};

struct Ray3 {
  Vec3 origin;     // optical centre in the world (m)
  Vec3 direction;  // unit
  Vec3 in_plane;   // unit, in the scan plane, perpendicular to direction (towards higher steps)
};

// The frame chain world <- robot (pose) <- rig (mount, rotation about robot +x by the rig angle)
// <- scanner (optical offset, tilt about the scanner's y axis) applied to the 2D beam direction
// (cos theta, sin theta, 0) of step angle theta.
class RigGeometry {
 public:
  explicit RigGeometry(const RigConfig& rig) : rig_(rig) {}

  Ray3 beam(const sim::Pose2& robot, double rig_angle, double step_angle) const {
    const Vec3 d_scanner{std::cos(step_angle), std::sin(step_angle), 0.0};
    const Vec3 p_scanner{-std::sin(step_angle), std::cos(step_angle), 0.0};
    return {to_world(robot, rig_angle, rig_.optical_offset),
            to_world_dir(robot, rig_angle, d_scanner), to_world_dir(robot, rig_angle, p_scanner)};
  }

  // The optical centre in the world.
  Vec3 optical_centre(const sim::Pose2& robot, double rig_angle) const {
    return to_world(robot, rig_angle, rig_.optical_offset);
  }

 private:
  Vec3 to_world_dir(const sim::Pose2& robot, double rig_angle, Vec3 v_scanner) const {
    return rotate_z(rotate_x(rotate_y(v_scanner, -rig_.tilt), rig_angle), robot.yaw);
  }
  Vec3 to_world(const sim::Pose2& robot, double rig_angle, Vec3 p_rotating) const {
    const Vec3 p_robot = rig_.mount + rotate_x(p_rotating, rig_angle);
    return Vec3{robot.x, robot.y, 0.0} + rotate_z(p_robot, robot.yaw);
  }

  RigConfig rig_;
};

}  // namespace refmap::sim3d
