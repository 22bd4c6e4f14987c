// The rig motor as a Dynamixel X-series servo (Protocol 2.0) on a serial/USB port.
//
// A background thread opens the port (raw, exclusive), runs the start sequence (ping and model
// check, torque off, velocity mode, return delay 0, bus watchdog, torque on, goal velocity),
// then polls the 16-byte state block at address 120 every poll_period with host send/receive
// stamps, checking the alert bit on every reply, detecting stalls and over-temperature. A lost
// link (read/write error, hang-up, or too many timeouts in a row) is closed and reopened on the
// same path with back-off, the start sequence re-run and the angle re-anchored. stop() and the
// destructor set the goal velocity to 0 and torque off when the motor is reachable; when it is
// not, the bus watchdog stops it. docs/motor.md.
#pragma once

#include <memory>

#include "drivers/motor/dynamixel_options.hpp"
#include "drivers/motor/motor.hpp"

namespace refmap::motor {

class DynamixelMotor final : public RotatingRigMotor {
 public:
  // Throws std::invalid_argument when options.validate() fails.
  explicit DynamixelMotor(DynamixelOptions options);
  ~DynamixelMotor() override;
  DynamixelMotor(const DynamixelMotor&) = delete;
  DynamixelMotor& operator=(const DynamixelMotor&) = delete;

  void start(double rpm) override;
  void stop() override;
  bool pop_reading(MotorReading& out) override;
  MotorHealth health() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace refmap::motor
