#include "drivers/motor/protocol.hpp"

#include <cmath>

namespace refmap::motor {

std::string_view to_string(StatusErrorCode code) {
  switch (code) {
    case StatusErrorCode::None:
      return "none";
    case StatusErrorCode::ResultFail:
      return "result fail";
    case StatusErrorCode::Instruction:
      return "instruction error";
    case StatusErrorCode::Crc:
      return "CRC error";
    case StatusErrorCode::DataRange:
      return "data range error";
    case StatusErrorCode::DataLength:
      return "data length error";
    case StatusErrorCode::DataLimit:
      return "data limit error";
    case StatusErrorCode::Access:
      return "access error";
    case StatusErrorCode::Unknown:
      return "unknown error";
  }
  return "unknown error";
}

StatusError decode_status_error(std::uint8_t err) {
  StatusError e;
  e.alert = (err & 0x80U) != 0;
  e.raw_code = static_cast<std::uint8_t>(err & 0x7FU);
  e.code = e.raw_code <= 7 ? static_cast<StatusErrorCode>(e.raw_code) : StatusErrorCode::Unknown;
  return e;
}

std::uint8_t encode_status_error(StatusErrorCode code, bool alert) {
  return static_cast<std::uint8_t>((static_cast<std::uint8_t>(code) & 0x7FU) |
                                   (alert ? 0x80U : 0U));
}

std::int32_t velocity_units_from_rpm(double rpm) {
  return static_cast<std::int32_t>(std::lround(rpm / kRpmPerVelocityUnit));
}

StateBlock decode_state_block(const std::uint8_t* d) {
  StateBlock s;
  s.realtime_tick_ms = read_u16(d + 0);
  s.current =
      static_cast<std::int16_t>(read_u16(d + (address::kPresentCurrent - kStateBlockAddress)));
  s.velocity =
      static_cast<std::int32_t>(read_u32(d + (address::kPresentVelocity - kStateBlockAddress)));
  s.position =
      static_cast<std::int32_t>(read_u32(d + (address::kPresentPosition - kStateBlockAddress)));
  return s;
}

}  // namespace refmap::motor
