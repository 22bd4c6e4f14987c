// Dynamixel Protocol 2.0 packets: encoders for instructions (and status replies, for the
// emulator) and an incremental parser. Pure: no I/O, no clocks, no allocation.
//
// Frame: FF FF FD 00 | ID | LEN_L LEN_H | INST | [ERR] params | CRC_L CRC_H. In INST..params
// every FF FF FD is sent as FF FF FD FD; LEN (params + 3, or + 4 with ERR) and the CRC count
// the stuffed bytes. The CRC covers everything from the first FF to the last param.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "drivers/motor/protocol.hpp"

namespace refmap::motor {

inline constexpr std::size_t kHeaderBytes = 7;   // FF FF FD 00 ID LEN_L LEN_H
inline constexpr std::size_t kMaxLength = 1024;  // largest LEN accepted (stuffed bytes + CRC)
inline constexpr std::size_t kMaxPacketBytes = kHeaderBytes + kMaxLength;
inline constexpr std::size_t kMaxParams = 512;  // largest unstuffed parameter block encoded

// A packet's bytes in fixed storage, so encoding never allocates.
class PacketBuffer {
 public:
  std::span<const std::uint8_t> bytes() const { return {data_.data(), size_}; }
  std::span<std::uint8_t> mutable_bytes() { return {data_.data(), size_}; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  void clear() { size_ = 0; }

 private:
  friend class PacketWriter;
  std::array<std::uint8_t, kMaxPacketBytes> data_{};
  std::size_t size_ = 0;
};

// Encoders: each replaces `out` with one complete packet. They return false (and leave `out`
// empty) when the parameters do not fit kMaxParams.
bool encode_instruction(std::uint8_t id, Instruction instruction,
                        std::span<const std::uint8_t> params, PacketBuffer& out);
bool encode_status(std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> params,
                   PacketBuffer& out);

bool encode_ping(std::uint8_t id, PacketBuffer& out);
bool encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length, PacketBuffer& out);
bool encode_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                  PacketBuffer& out);
bool encode_reboot(std::uint8_t id, PacketBuffer& out);
bool encode_sync_read(std::uint16_t address, std::uint16_t length,
                      std::span<const std::uint8_t> ids, PacketBuffer& out);
// `data` holds ids.size() blocks of `length` bytes, one per id, in order.
bool encode_sync_write(std::uint16_t address, std::uint16_t length,
                       std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data,
                       PacketBuffer& out);

// Little-endian helpers for Write values of 1, 2 or 4 bytes.
bool encode_write_u8(std::uint8_t id, std::uint16_t address, std::uint8_t value, PacketBuffer& out);
bool encode_write_u16(std::uint8_t id, std::uint16_t address, std::uint16_t value,
                      PacketBuffer& out);
bool encode_write_u32(std::uint8_t id, std::uint16_t address, std::uint32_t value,
                      PacketBuffer& out);

// One decoded packet. `params` points into the parser and stays valid until the next call
// to feed() or next().
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;          // Instruction::Status (0x55) for replies
  StatusError error{};                   // replies only
  std::uint8_t raw_error = 0;            // replies only
  std::span<const std::uint8_t> params;  // unstuffed; for replies without the ERR byte
  bool is_status() const { return instruction == static_cast<std::uint8_t>(Instruction::Status); }
};

struct ParserCounters {
  std::uint64_t bytes = 0;
  std::uint64_t packets = 0;        // delivered
  std::uint64_t bad_crc = 0;        // framed but the CRC did not match
  std::uint64_t malformed = 0;      // LEN out of range, too short for its kind, bad stuffing
  std::uint64_t garbage_bytes = 0;  // bytes skipped while looking for a header
};

// Incremental parser, fed arbitrary chunks. On a bad CRC or a malformed frame it counts and
// resynchronises one byte after the rejected header, so a real header inside the rejected
// bytes is still found. Never throws; memory is fixed.
//
//   while (!in.empty()) {
//     in = in.subspan(parser.feed(in));
//     while (auto packet = parser.next()) handle(*packet);
//   }
class PacketParser {
 public:
  // Copies as many bytes as fit (always at least one after next() returned nullopt) and
  // returns how many were taken.
  std::size_t feed(std::span<const std::uint8_t> bytes);
  // The next complete packet in the buffered bytes, or nullopt when more bytes are needed.
  std::optional<Packet> next();
  // Drops buffered bytes (e.g. after a reconnect); counters stay.
  void reset();
  const ParserCounters& counters() const { return counters_; }
  std::size_t buffered() const { return end_ - begin_; }

 private:
  void skip(std::size_t n, bool garbage);
  void compact();

  static constexpr std::size_t kCapacity = 2 * kMaxPacketBytes;
  std::array<std::uint8_t, kCapacity> buffer_{};
  std::size_t begin_ = 0, end_ = 0;
  std::array<std::uint8_t, kMaxPacketBytes> unstuffed_{};
  ParserCounters counters_{};
};

}  // namespace refmap::motor
