#include "tools/sim/motor/xm430_emulator.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::sim::motor {

namespace m = refmap::motor;
namespace a = refmap::motor::address;
using m::StatusErrorCode;

namespace {

constexpr double kTicksPerSecondPerUnit = m::kRpmPerVelocityUnit / 60.0 * m::kTicksPerTurn;

// Areas a Write may not touch: identity, hardware error status, the present values.
bool read_only(std::uint16_t address) {
  return address <= a::kFirmwareVersion || address == a::kHardwareErrorStatus ||
         (address >= a::kRealtimeTick && address <= a::kPresentTemperature);
}

}  // namespace

Xm430Emulator::Xm430Emulator(Xm430Config config, double now_s) : config_(config) {
  m::write_u16(table_.data() + a::kModelNumber, config_.model_number);
  table_[a::kFirmwareVersion] = config_.firmware;
  table_[a::kId] = config_.id;
  table_[a::kBaudRate] = 1;  // 57600
  table_[a::kReturnDelay] = 250;
  table_[a::kOperatingMode] = 3;  // position mode, the factory default
  table_[a::kTemperatureLimit] = 80;
  m::write_u32(table_.data() + a::kVelocityLimit,
               static_cast<std::uint32_t>(config_.velocity_limit));
  table_[a::kPresentTemperature] = config_.temperature_c;
  position_ = config_.initial_position;
  power_on_s_ = now_s;
  reset_ram(now_s);
}

void Xm430Emulator::reset_ram(double now_s) {
  table_[a::kTorqueEnable] = 0;
  table_[a::kHardwareErrorStatus] = 0;
  table_[a::kBusWatchdog] = 0;
  m::write_u32(table_.data() + a::kGoalVelocity, 0);
  last_advance_s_ = now_s;
  last_instruction_s_ = now_s;
}

std::int32_t Xm430Emulator::goal_velocity() const {
  return static_cast<std::int32_t>(m::read_u32(table_.data() + a::kGoalVelocity));
}

bool Xm430Emulator::can_move() const {
  return table_[a::kTorqueEnable] == 1 && table_[a::kOperatingMode] == m::kVelocityMode &&
         static_cast<std::int8_t>(table_[a::kBusWatchdog]) != -1 && !blocked_ &&
         table_[a::kHardwareErrorStatus] == 0;
}

void Xm430Emulator::advance(double now_s) {
  const auto watchdog = static_cast<std::int8_t>(table_[a::kBusWatchdog]);
  // The watchdog expires at a definite instant: move up to it, then stop.
  double until = now_s;
  bool expire = false;
  if (watchdog > 0) {
    const double expiry = last_instruction_s_ + watchdog * m::kBusWatchdogUnitMs / 1000.0;
    if (expiry <= now_s) {
      until = std::max(expiry, last_advance_s_);
      expire = true;
    }
  }
  if (until > last_advance_s_ && can_move())
    position_ += goal_velocity() * kTicksPerSecondPerUnit * (until - last_advance_s_);
  last_advance_s_ = std::max(last_advance_s_, now_s);
  if (expire) table_[a::kBusWatchdog] = 0xFF;  // -1
}

void Xm430Emulator::refresh_present(double now_s) {
  advance(now_s);
  const double ms = (now_s - power_on_s_) * 1000.0;
  const auto tick =
      static_cast<std::uint16_t>(static_cast<std::int64_t>(ms) % m::kRealtimeTickModulo);
  m::write_u16(table_.data() + a::kRealtimeTick, tick);
  const bool moving = can_move() && goal_velocity() != 0;
  table_[122] = moving ? 1 : 0;  // Moving
  m::write_u16(table_.data() + a::kPresentCurrent, static_cast<std::uint16_t>(moving ? 40 : 0));
  m::write_u32(table_.data() + a::kPresentVelocity,
               static_cast<std::uint32_t>(moving ? goal_velocity() : 0));
  // The register is 32 bits and wraps like the real one; int64 -> uint32 is modular.
  const auto counter = static_cast<std::int64_t>(std::floor(position_ - counter_offset_));
  m::write_u32(table_.data() + a::kPresentPosition, static_cast<std::uint32_t>(counter));
  m::write_u16(table_.data() + a::kPresentInputVoltage, 120);
}

std::uint8_t Xm430Emulator::status_byte(StatusErrorCode code) const {
  return m::encode_status_error(code, table_[a::kHardwareErrorStatus] != 0);
}

std::uint8_t Xm430Emulator::write(std::uint16_t address, std::span<const std::uint8_t> data) {
  if (data.empty() || address + data.size() > kTableSize)
    return status_byte(StatusErrorCode::Access);
  const bool torque_on = table_[a::kTorqueEnable] == 1;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const auto at = static_cast<std::uint16_t>(address + i);
    if (read_only(at)) return status_byte(StatusErrorCode::Access);
    if (at < a::kEepromEnd && torque_on) return status_byte(StatusErrorCode::Access);
  }
  const bool touches_goal =
      address <= a::kGoalVelocity + 3 && a::kGoalVelocity < address + data.size();
  if (touches_goal) {
    if (static_cast<std::int8_t>(table_[a::kBusWatchdog]) == -1)
      return status_byte(StatusErrorCode::DataRange);
    if (address != a::kGoalVelocity || data.size() < 4)
      return status_byte(StatusErrorCode::DataLength);
    const auto v = static_cast<std::int32_t>(m::read_u32(data.data()));
    const auto limit = static_cast<std::int32_t>(m::read_u32(table_.data() + a::kVelocityLimit));
    if (v > limit || v < -limit) return status_byte(StatusErrorCode::DataLimit);
  }
  if (address == a::kTorqueEnable && data[0] > 1) return status_byte(StatusErrorCode::DataRange);
  if (address == a::kTorqueEnable && data[0] == 1 && table_[a::kHardwareErrorStatus] != 0)
    return status_byte(StatusErrorCode::ResultFail);
  if (address == a::kBusWatchdog) {
    const auto v = static_cast<std::int8_t>(data[0]);
    if (v < 0) return status_byte(StatusErrorCode::DataRange);
  }
  std::copy(data.begin(), data.end(), table_.begin() + address);
  return status_byte(StatusErrorCode::None);
}

void Xm430Emulator::handle(const m::Packet& packet, double now_s, m::PacketBuffer& reply) {
  reply.clear();
  if (packet.is_status()) return;
  const bool broadcast = packet.id == m::kBroadcastId;
  if (!broadcast && packet.id != config_.id) return;
  advance(now_s);  // motion so far at the old settings
  last_instruction_s_ = now_s;
  ++instructions_;
  const auto p = packet.params;
  const auto inst = static_cast<m::Instruction>(packet.instruction);
  switch (inst) {
    case m::Instruction::Ping: {
      std::array<std::uint8_t, 3> d{};
      m::write_u16(d.data(), config_.model_number);
      d[2] = config_.firmware;
      m::encode_status(config_.id, status_byte(StatusErrorCode::None), d, reply);
      return;
    }
    case m::Instruction::Read:
    case m::Instruction::SyncRead: {
      const bool sync = inst == m::Instruction::SyncRead;
      if (broadcast != sync) return;  // a plain read must be addressed; a sync read broadcast
      if (p.size() < 4) {
        if (!sync)
          m::encode_status(config_.id, status_byte(StatusErrorCode::DataLength), {}, reply);
        return;
      }
      if (sync && std::find(p.begin() + 4, p.end(), config_.id) == p.end()) return;
      const std::uint16_t address = m::read_u16(p.data());
      const std::uint16_t length = m::read_u16(p.data() + 2);
      if (length == 0 || address + length > kTableSize || length > m::kMaxParams) {
        m::encode_status(config_.id, status_byte(StatusErrorCode::Access), {}, reply);
        return;
      }
      refresh_present(now_s);
      m::encode_status(config_.id, status_byte(StatusErrorCode::None),
                       std::span<const std::uint8_t>(table_.data() + address, length), reply);
      return;
    }
    case m::Instruction::Write: {
      if (broadcast) {
        if (p.size() >= 3) write(m::read_u16(p.data()), p.subspan(2));
        return;
      }
      if (p.size() < 3) {
        m::encode_status(config_.id, status_byte(StatusErrorCode::DataLength), {}, reply);
        return;
      }
      const std::uint8_t err = write(m::read_u16(p.data()), p.subspan(2));
      m::encode_status(config_.id, err, {}, reply);
      return;
    }
    case m::Instruction::SyncWrite: {
      if (!broadcast || p.size() < 4) return;
      const std::uint16_t address = m::read_u16(p.data());
      const std::uint16_t length = m::read_u16(p.data() + 2);
      for (std::size_t at = 4; length > 0 && at + 1 + length <= p.size(); at += 1 + length)
        if (p[at] == config_.id) write(address, p.subspan(at + 1, length));
      return;
    }
    case m::Instruction::Reboot: {
      if (broadcast) return;
      m::encode_status(config_.id, m::encode_status_error(StatusErrorCode::None, false), {}, reply);
      // Present position restarts within one turn, as after a power cycle; the shaft stays.
      counter_offset_ = std::floor(position_ / m::kTicksPerTurn) * m::kTicksPerTurn;
      power_on_s_ = now_s;
      reset_ram(now_s);
      ++reboots_;
      return;
    }
    default:
      if (!broadcast)
        m::encode_status(config_.id, status_byte(StatusErrorCode::Instruction), {}, reply);
      return;
  }
}

void Xm430Emulator::set_temperature(std::uint8_t celsius) {
  table_[a::kPresentTemperature] = celsius;
}

void Xm430Emulator::set_hardware_error(std::uint8_t bits) {
  table_[a::kHardwareErrorStatus] |= bits;
  if (bits != 0) table_[a::kTorqueEnable] = 0;  // the servo switches itself off
}

void Xm430Emulator::expire_watchdog() {
  if (static_cast<std::int8_t>(table_[a::kBusWatchdog]) > 0) table_[a::kBusWatchdog] = 0xFF;
}

Xm430State Xm430Emulator::state() const {
  Xm430State s;
  s.torque_enabled = table_[a::kTorqueEnable] == 1;
  s.operating_mode = table_[a::kOperatingMode];
  s.bus_watchdog = static_cast<std::int8_t>(table_[a::kBusWatchdog]);
  s.goal_velocity = goal_velocity();
  s.return_delay = table_[a::kReturnDelay];
  s.hardware_error = table_[a::kHardwareErrorStatus];
  s.temperature_c = table_[a::kPresentTemperature];
  s.position_ticks = position_;
  s.present_position = static_cast<std::int64_t>(std::floor(position_ - counter_offset_));
  s.angle_rad = angle_rad();
  s.moving = can_move() && goal_velocity() != 0;
  s.watchdog_expired = s.bus_watchdog == -1;
  s.instructions = instructions_;
  s.reboots = reboots_;
  return s;
}

double Xm430Emulator::angle_rad() const { return position_ * m::kRadPerTick; }

}  // namespace refmap::sim::motor
