#include "drivers/motor/packet.hpp"

#include <algorithm>
#include <cstring>

#include "drivers/motor/crc.hpp"

namespace refmap::motor {

// Appends a frame to a PacketBuffer, stuffing the body as it goes.
class PacketWriter {
 public:
  explicit PacketWriter(PacketBuffer& out) : out_(out) {
    out_.size_ = 0;
    for (const std::uint8_t b : {0xFF, 0xFF, 0xFD, 0x00}) raw(static_cast<std::uint8_t>(b));
  }
  void id(std::uint8_t value) {
    raw(value);
    raw(0);  // LEN, patched in finish()
    raw(0);
    body_start_ = out_.size_;
  }
  void body(std::uint8_t b) {
    raw(b);
    const std::size_t n = out_.size_ - body_start_;
    const std::uint8_t* p = out_.data_.data() + out_.size_;
    if (n >= 3 && p[-3] == 0xFF && p[-2] == 0xFF && p[-1] == 0xFD) raw(0xFD);
  }
  void finish() {
    const std::size_t length = out_.size_ - body_start_ + 2;
    write_u16(out_.data_.data() + 5, static_cast<std::uint16_t>(length));
    const std::uint16_t crc = crc16(std::span<const std::uint8_t>(out_.data_.data(), out_.size_));
    raw(static_cast<std::uint8_t>(crc & 0xFFU));
    raw(static_cast<std::uint8_t>(crc >> 8));
  }

 private:
  void raw(std::uint8_t b) { out_.data_[out_.size_++] = b; }
  PacketBuffer& out_;
  std::size_t body_start_ = 0;
};

namespace {

// Worst case stuffing adds one byte per three, plus header, INST, ERR, CRC.
static_assert(kHeaderBytes + 2 + kMaxParams * 4 / 3 + 1 + 2 <= kMaxPacketBytes);

bool encode_frame(std::uint8_t id, std::uint8_t instruction, const std::uint8_t* error,
                  std::span<const std::uint8_t> params, PacketBuffer& out) {
  if (params.size() > kMaxParams) {
    out.clear();
    return false;
  }
  PacketWriter w(out);
  w.id(id);
  w.body(instruction);
  if (error) w.body(*error);
  for (const std::uint8_t b : params) w.body(b);
  w.finish();
  return true;
}

}  // namespace

bool encode_instruction(std::uint8_t id, Instruction instruction,
                        std::span<const std::uint8_t> params, PacketBuffer& out) {
  return encode_frame(id, static_cast<std::uint8_t>(instruction), nullptr, params, out);
}

bool encode_status(std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> params,
                   PacketBuffer& out) {
  return encode_frame(id, static_cast<std::uint8_t>(Instruction::Status), &error, params, out);
}

bool encode_ping(std::uint8_t id, PacketBuffer& out) {
  return encode_instruction(id, Instruction::Ping, {}, out);
}

bool encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length, PacketBuffer& out) {
  std::array<std::uint8_t, 4> p{};
  write_u16(p.data(), address);
  write_u16(p.data() + 2, length);
  return encode_instruction(id, Instruction::Read, p, out);
}

bool encode_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                  PacketBuffer& out) {
  if (data.size() + 2 > kMaxParams) {
    out.clear();
    return false;
  }
  std::array<std::uint8_t, kMaxParams> p{};
  write_u16(p.data(), address);
  std::copy(data.begin(), data.end(), p.begin() + 2);
  return encode_instruction(id, Instruction::Write,
                            std::span<const std::uint8_t>(p.data(), data.size() + 2), out);
}

bool encode_write_u8(std::uint8_t id, std::uint16_t address, std::uint8_t value,
                     PacketBuffer& out) {
  return encode_write(id, address, std::span<const std::uint8_t>(&value, 1), out);
}

bool encode_write_u16(std::uint8_t id, std::uint16_t address, std::uint16_t value,
                      PacketBuffer& out) {
  std::array<std::uint8_t, 2> d{};
  write_u16(d.data(), value);
  return encode_write(id, address, d, out);
}

bool encode_write_u32(std::uint8_t id, std::uint16_t address, std::uint32_t value,
                      PacketBuffer& out) {
  std::array<std::uint8_t, 4> d{};
  write_u32(d.data(), value);
  return encode_write(id, address, d, out);
}

bool encode_reboot(std::uint8_t id, PacketBuffer& out) {
  return encode_instruction(id, Instruction::Reboot, {}, out);
}

bool encode_sync_read(std::uint16_t address, std::uint16_t length,
                      std::span<const std::uint8_t> ids, PacketBuffer& out) {
  if (ids.size() + 4 > kMaxParams) {
    out.clear();
    return false;
  }
  std::array<std::uint8_t, kMaxParams> p{};
  write_u16(p.data(), address);
  write_u16(p.data() + 2, length);
  std::copy(ids.begin(), ids.end(), p.begin() + 4);
  return encode_instruction(kBroadcastId, Instruction::SyncRead,
                            std::span<const std::uint8_t>(p.data(), ids.size() + 4), out);
}

bool encode_sync_write(std::uint16_t address, std::uint16_t length,
                       std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data,
                       PacketBuffer& out) {
  const std::size_t total = 4 + ids.size() * (1 + std::size_t{length});
  if (data.size() != ids.size() * length || total > kMaxParams) {
    out.clear();
    return false;
  }
  std::array<std::uint8_t, kMaxParams> p{};
  write_u16(p.data(), address);
  write_u16(p.data() + 2, length);
  std::size_t at = 4;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    p[at++] = ids[i];
    std::copy_n(data.begin() + static_cast<std::ptrdiff_t>(i * length), length, p.begin() + at);
    at += length;
  }
  return encode_instruction(kBroadcastId, Instruction::SyncWrite,
                            std::span<const std::uint8_t>(p.data(), at), out);
}

// ---------------------------------------------------------------------------------------------

std::size_t PacketParser::feed(std::span<const std::uint8_t> bytes) {
  if (end_ + bytes.size() > kCapacity) compact();
  const std::size_t n = std::min(bytes.size(), kCapacity - end_);
  std::memcpy(buffer_.data() + end_, bytes.data(), n);
  end_ += n;
  counters_.bytes += n;
  return n;
}

void PacketParser::reset() { begin_ = end_ = 0; }

void PacketParser::compact() {
  if (begin_ == 0) return;
  std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
  end_ -= begin_;
  begin_ = 0;
}

void PacketParser::skip(std::size_t n, bool garbage) {
  begin_ += n;
  if (garbage) counters_.garbage_bytes += n;
}

std::optional<Packet> PacketParser::next() {
  static constexpr std::array<std::uint8_t, 4> kHeader{0xFF, 0xFF, 0xFD, 0x00};
  for (;;) {
    const std::uint8_t* data = buffer_.data() + begin_;
    const std::size_t available = end_ - begin_;
    // Find the header; keep a trailing partial header for the next feed.
    std::size_t h = 0;
    for (; h < available; ++h) {
      const std::size_t n = std::min<std::size_t>(4, available - h);
      if (std::equal(data + h, data + h + n, kHeader.begin())) break;
    }
    if (h > 0) skip(h, true);
    data = buffer_.data() + begin_;
    if (end_ - begin_ < kHeaderBytes) {
      compact();
      return std::nullopt;
    }
    const std::size_t length = read_u16(data + 5);
    const std::uint8_t id = data[4];
    // LEN counts INST + CRC at least; a status also has ERR. ID FD would read as a header.
    if (length < 3 || length > kMaxLength || id == 0xFD || id == 0xFF) {
      ++counters_.malformed;
      skip(1, false);
      continue;
    }
    if (end_ - begin_ < kHeaderBytes + length) {
      compact();
      return std::nullopt;
    }
    const std::size_t crc_at = kHeaderBytes + length - 2;
    const std::uint16_t expected = read_u16(data + crc_at);
    if (crc16(std::span<const std::uint8_t>(data, crc_at)) != expected) {
      ++counters_.bad_crc;
      skip(1, false);
      continue;
    }
    // Unstuff INST..params: FF FF FD FD -> FF FF FD. FF FF FD followed by anything else
    // cannot have been sent by a conforming sender.
    std::size_t out = 0;
    bool bad_stuffing = false;
    for (std::size_t i = kHeaderBytes; i < crc_at; ++i) {
      unstuffed_[out++] = data[i];
      if (out >= 3 && unstuffed_[out - 3] == 0xFF && unstuffed_[out - 2] == 0xFF &&
          unstuffed_[out - 1] == 0xFD) {
        if (i + 1 < crc_at && data[i + 1] == 0xFD) {
          ++i;
        } else {
          bad_stuffing = true;
          break;
        }
      }
    }
    Packet p;
    p.id = id;
    p.instruction = unstuffed_[0];
    std::size_t params_at = 1;
    if (p.is_status()) {
      if (out < 2)
        bad_stuffing = true;
      else {
        p.raw_error = unstuffed_[1];
        p.error = decode_status_error(p.raw_error);
        params_at = 2;
      }
    }
    if (bad_stuffing) {
      ++counters_.malformed;
      skip(1, false);
      continue;
    }
    p.params = std::span<const std::uint8_t>(unstuffed_.data() + params_at, out - params_at);
    skip(kHeaderBytes + length, false);
    ++counters_.packets;
    return p;
  }
}

}  // namespace refmap::motor
