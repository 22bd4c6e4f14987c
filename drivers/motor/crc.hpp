// CRC-16 of Dynamixel Protocol 2.0: polynomial 0x8005, initial value 0, no reflection, no final
// XOR (the "BUYPASS" variant; "123456789" gives 0xFEE8).
#pragma once

#include <cstdint>
#include <span>

namespace refmap::motor {

// `crc` continues a CRC over earlier bytes (0 to start).
std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0);

}  // namespace refmap::motor
