// Dynamixel Protocol 2.0 vocabulary: instructions, status errors, the XM430/XH430 control table
// and its units (../shared/reference/notes/dynamixel.md). Pure: no I/O.
#pragma once

#include <cstdint>
#include <numbers>
#include <string_view>

namespace refmap::motor {

inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kMaxId = 252;

enum class Instruction : std::uint8_t {
  Ping = 0x01,
  Read = 0x02,
  Write = 0x03,
  Reboot = 0x08,
  Status = 0x55,  // the reply
  SyncRead = 0x82,
  SyncWrite = 0x83,
  BulkRead = 0x92,
};

// The low 7 bits of a status packet's ERR byte.
enum class StatusErrorCode : std::uint8_t {
  None = 0,
  ResultFail = 1,
  Instruction = 2,
  Crc = 3,
  DataRange = 4,
  DataLength = 5,
  DataLimit = 6,
  Access = 7,
  Unknown = 0x7F,  // any other value of the low bits
};
std::string_view to_string(StatusErrorCode code);

struct StatusError {
  StatusErrorCode code = StatusErrorCode::None;
  std::uint8_t raw_code = 0;  // the low 7 bits as sent
  bool alert = false;         // bit 7: a hardware error is latched (read address 70)
  bool ok() const { return code == StatusErrorCode::None; }
};
StatusError decode_status_error(std::uint8_t err);
std::uint8_t encode_status_error(StatusErrorCode code, bool alert);

// Bits of Hardware Error Status (address 70).
namespace hardware_error {
inline constexpr std::uint8_t kInputVoltage = 1U << 0;
inline constexpr std::uint8_t kOverheating = 1U << 2;
inline constexpr std::uint8_t kMotorEncoder = 1U << 3;
inline constexpr std::uint8_t kElectricalShock = 1U << 4;
inline constexpr std::uint8_t kOverload = 1U << 5;
}  // namespace hardware_error

// XM430/XH430 control table addresses (EEPROM below 64: writable with torque off only).
namespace address {
inline constexpr std::uint16_t kModelNumber = 0;        // 2
inline constexpr std::uint16_t kFirmwareVersion = 6;    // 1
inline constexpr std::uint16_t kId = 7;                 // 1
inline constexpr std::uint16_t kBaudRate = 8;           // 1
inline constexpr std::uint16_t kReturnDelay = 9;        // 1, 2 us units
inline constexpr std::uint16_t kOperatingMode = 11;     // 1
inline constexpr std::uint16_t kTemperatureLimit = 31;  // 1, degC
inline constexpr std::uint16_t kMaxVoltageLimit = 32;   // 2
inline constexpr std::uint16_t kMinVoltageLimit = 34;   // 2
inline constexpr std::uint16_t kCurrentLimit = 38;      // 2
inline constexpr std::uint16_t kVelocityLimit = 44;     // 4
inline constexpr std::uint16_t kEepromEnd = 64;
inline constexpr std::uint16_t kTorqueEnable = 64;          // 1
inline constexpr std::uint16_t kHardwareErrorStatus = 70;   // 1
inline constexpr std::uint16_t kBusWatchdog = 98;           // 1, 20 ms units, -1 = expired
inline constexpr std::uint16_t kGoalVelocity = 104;         // 4, signed, 0.229 rpm
inline constexpr std::uint16_t kProfileAcceleration = 108;  // 4
inline constexpr std::uint16_t kRealtimeTick = 120;         // 2, ms, wraps at 32767
inline constexpr std::uint16_t kPresentCurrent = 126;       // 2, signed
inline constexpr std::uint16_t kPresentVelocity = 128;      // 4, signed, 0.229 rpm
inline constexpr std::uint16_t kPresentPosition = 132;      // 4, signed, 4096 per turn
inline constexpr std::uint16_t kPresentInputVoltage = 144;  // 2, 0.1 V
inline constexpr std::uint16_t kPresentTemperature = 146;   // 1, degC
}  // namespace address

inline constexpr std::uint8_t kVelocityMode = 1;

// One read of 16 bytes at 120 gives tick, current, velocity and position together.
inline constexpr std::uint16_t kStateBlockAddress = address::kRealtimeTick;
inline constexpr std::uint16_t kStateBlockLength = 16;

inline constexpr double kRpmPerVelocityUnit = 0.229;
inline constexpr std::int32_t kTicksPerTurn = 4096;
inline constexpr std::int32_t kRealtimeTickModulo = 32768;  // 0..32767
inline constexpr double kBusWatchdogUnitMs = 20.0;
inline constexpr double kRadPerTick = 2.0 * std::numbers::pi / kTicksPerTurn;
inline constexpr double kRadPerSecondPerVelocityUnit =
    kRpmPerVelocityUnit * 2.0 * std::numbers::pi / 60.0;
inline constexpr double kMilliampPerCurrentUnit = 2.69;  // XM430

// Nearest goal-velocity unit to `rpm` (10 rpm -> 44, i.e. 10.08 rpm).
std::int32_t velocity_units_from_rpm(double rpm);

// Little-endian field access for control-table data.
inline std::uint16_t read_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t read_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline void write_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFFU);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void write_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
}

// The 16-byte state block (address 120..135) decoded.
struct StateBlock {
  std::uint16_t realtime_tick_ms = 0;
  std::int16_t current = 0;   // 2.69 mA units
  std::int32_t velocity = 0;  // 0.229 rpm units
  std::int32_t position = 0;  // ticks, 4096 per turn
};
StateBlock decode_state_block(const std::uint8_t* data16);

}  // namespace refmap::motor
