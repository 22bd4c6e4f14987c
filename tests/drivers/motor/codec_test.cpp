// The Dynamixel Protocol 2.0 codec against the published vectors
// (../shared/reference/notes/dynamixel.md, copied here as literals so the test needs no file).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

#include "drivers/motor/crc.hpp"
#include "drivers/motor/packet.hpp"
#include "drivers/motor/protocol.hpp"

namespace refmap::motor {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(const PacketBuffer& b) { return {b.bytes().begin(), b.bytes().end()}; }

// Bit-by-bit CRC-16/BUYPASS straight from its definition, independent of the table codec.
std::uint16_t reference_crc(const Bytes& data) {
  std::uint16_t crc = 0;
  for (const std::uint8_t byte : data) {
    crc ^= static_cast<std::uint16_t>(byte << 8);
    for (int i = 0; i < 8; ++i)
      crc = (crc & 0x8000U) ? static_cast<std::uint16_t>((crc << 1) ^ 0x8005U)
                            : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

std::vector<Packet> parse_all(PacketParser& parser, const Bytes& in, std::vector<Bytes>* params) {
  std::vector<Packet> out;
  std::span<const std::uint8_t> rest(in);
  while (!rest.empty()) {
    rest = rest.subspan(parser.feed(rest));
    while (auto p = parser.next()) {
      out.push_back(*p);
      if (params) params->emplace_back(p->params.begin(), p->params.end());
    }
  }
  return out;
}

TEST(MotorCrc, CheckValueOfBuypass) {
  const std::string_view check = "123456789";
  const Bytes data(check.begin(), check.end());
  EXPECT_EQ(crc16(data), 0xFEE8);
  EXPECT_EQ(reference_crc(data), 0xFEE8);
}

TEST(MotorCrc, TableMatchesBitwiseDefinitionOnRandomData) {
  std::mt19937 rng(7);
  for (int round = 0; round < 200; ++round) {
    Bytes data(rng() % 64);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(crc16(data), reference_crc(data));
    // Continuing a CRC over a split equals the CRC of the whole.
    const std::size_t cut = data.empty() ? 0 : rng() % data.size();
    const std::span<const std::uint8_t> all(data);
    EXPECT_EQ(crc16(all.subspan(cut), crc16(all.first(cut))), crc16(all));
  }
}

TEST(MotorCodec, PingVector) {
  PacketBuffer out;
  ASSERT_TRUE(encode_ping(1, out));
  EXPECT_EQ(bytes_of(out), (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E}));
}

TEST(MotorCodec, ReadPresentPositionVector) {
  PacketBuffer out;
  ASSERT_TRUE(encode_read(1, address::kPresentPosition, 4, out));
  EXPECT_EQ(bytes_of(out), (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04,
                                  0x00, 0x1D, 0x15}));
}

TEST(MotorCodec, StatusReplyVectorDecodesPosition166) {
  const Bytes wire{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55,
                   0x00, 0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0};
  PacketParser parser;
  std::vector<Bytes> params;
  const auto packets = parse_all(parser, wire, &params);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_TRUE(packets[0].is_status());
  EXPECT_EQ(packets[0].id, 1);
  EXPECT_TRUE(packets[0].error.ok());
  EXPECT_FALSE(packets[0].error.alert);
  ASSERT_EQ(params[0].size(), 4U);
  EXPECT_EQ(static_cast<std::int32_t>(read_u32(params[0].data())), 166);
  // And the encoder produces the same bytes.
  PacketBuffer out;
  const Bytes position{0xA6, 0x00, 0x00, 0x00};
  ASSERT_TRUE(encode_status(1, 0, position, out));
  EXPECT_EQ(bytes_of(out), wire);
}

TEST(MotorCodec, SyncReadVector) {
  PacketBuffer out;
  const Bytes ids{1, 2};
  ASSERT_TRUE(encode_sync_read(address::kPresentPosition, 4, ids, out));
  EXPECT_EQ(bytes_of(out), (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82, 0x84, 0x00, 0x04,
                                  0x00, 0x01, 0x02, 0xCE, 0xFA}));
}

TEST(MotorCodec, RebootVector) {
  PacketBuffer out;
  ASSERT_TRUE(encode_reboot(1, out));
  EXPECT_EQ(bytes_of(out), (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x08, 0x2F, 0x4E}));
}

TEST(MotorCodec, WriteGoalVelocity44Vector) {
  PacketBuffer out;
  ASSERT_TRUE(encode_write_u32(1, address::kGoalVelocity, 44, out));
  EXPECT_EQ(bytes_of(out), (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x03, 0x68, 0x00, 0x2C,
                                  0x00, 0x00, 0x00, 0xF0, 0x59}));
  EXPECT_EQ(velocity_units_from_rpm(10.0), 44);  // "10 rpm is about 44 units"
}

TEST(MotorCodec, EveryVectorParsesBackWithItsFields) {
  const std::vector<Bytes> vectors{
      {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E},
      {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15},
      {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82, 0x84, 0x00, 0x04, 0x00, 0x01, 0x02, 0xCE,
       0xFA},
      {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x08, 0x2F, 0x4E},
      {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x03, 0x68, 0x00, 0x2C, 0x00, 0x00, 0x00, 0xF0,
       0x59}};
  const std::vector<std::uint8_t> instructions{0x01, 0x02, 0x82, 0x08, 0x03};
  const std::vector<std::uint8_t> ids{1, 1, 0xFE, 1, 1};
  const std::vector<std::size_t> param_counts{0, 4, 6, 0, 6};
  Bytes stream;
  for (const auto& v : vectors) stream.insert(stream.end(), v.begin(), v.end());
  PacketParser parser;
  const auto packets = parse_all(parser, stream, nullptr);
  ASSERT_EQ(packets.size(), vectors.size());
  for (std::size_t i = 0; i < packets.size(); ++i) {
    EXPECT_EQ(packets[i].instruction, instructions[i]);
    EXPECT_EQ(packets[i].id, ids[i]);
    EXPECT_EQ(packets[i].params.size(), param_counts[i]);
  }
  EXPECT_EQ(parser.counters().bad_crc, 0U);
  EXPECT_EQ(parser.counters().garbage_bytes, 0U);
}

// FF FF FD inside the body gains an FD; LEN and the CRC count the stuffed bytes.
TEST(MotorCodec, ByteStuffingBothWays) {
  PacketBuffer out;
  const Bytes data{0xFF, 0xFF, 0xFD, 0x00};
  ASSERT_TRUE(encode_write(1, 0x0068, data, out));
  Bytes expected{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x0A, 0x00, 0x03,
                 0x68, 0x00, 0xFF, 0xFF, 0xFD, 0xFD, 0x00};
  const std::uint16_t crc = reference_crc(expected);
  expected.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  expected.push_back(static_cast<std::uint8_t>(crc >> 8));
  EXPECT_EQ(bytes_of(out), expected);

  PacketParser parser;
  std::vector<Bytes> params;
  ASSERT_EQ(parse_all(parser, expected, &params).size(), 1U);
  EXPECT_EQ(params[0], (Bytes{0x68, 0x00, 0xFF, 0xFF, 0xFD, 0x00}));
}

TEST(MotorCodec, StuffingPatternAcrossAddressAndDataAndInStatus) {
  // Address FF FF then data FD: the pattern spans parameters; status: ERR is part of the body.
  PacketBuffer out;
  const Bytes data{0xFD, 0xFF, 0xFF, 0xFD, 0xFD};
  ASSERT_TRUE(encode_write(7, 0xFFFF, data, out));
  PacketParser parser;
  std::vector<Bytes> params;
  ASSERT_EQ(parse_all(parser, bytes_of(out), &params).size(), 1U);
  EXPECT_EQ(params[0], (Bytes{0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD, 0xFD}));
  // LEN = INST + 7 params + 2 stuffing bytes + CRC.
  EXPECT_EQ(read_u16(out.bytes().data() + 5), 1 + 7 + 2 + 2);

  const Bytes status_params{0xFF, 0xFD, 0x01};
  ASSERT_TRUE(encode_status(3, 0xFF, status_params, out));  // ERR FF: FF FF FD from ERR on
  params.clear();
  const auto packets = parse_all(parser, bytes_of(out), &params);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_EQ(packets[0].raw_error, 0xFF);
  EXPECT_EQ(params[0], status_params);
}

TEST(MotorCodec, StatusErrorDecoding) {
  for (std::uint8_t code = 0; code <= 7; ++code) {
    const StatusError plain = decode_status_error(code);
    EXPECT_EQ(static_cast<std::uint8_t>(plain.code), code);
    EXPECT_FALSE(plain.alert);
    const StatusError alerted = decode_status_error(static_cast<std::uint8_t>(code | 0x80));
    EXPECT_EQ(static_cast<std::uint8_t>(alerted.code), code);
    EXPECT_TRUE(alerted.alert);
  }
  EXPECT_EQ(decode_status_error(0x03).code, StatusErrorCode::Crc);
  EXPECT_EQ(decode_status_error(0x07).code, StatusErrorCode::Access);
  EXPECT_EQ(decode_status_error(0x80).code, StatusErrorCode::None);
  EXPECT_TRUE(decode_status_error(0x80).ok());
  EXPECT_EQ(decode_status_error(0x25).code, StatusErrorCode::Unknown);
  EXPECT_EQ(decode_status_error(0x25).raw_code, 0x25);
}

TEST(MotorParser, ByteByByteEqualsWhole) {
  PacketBuffer a, b;
  encode_read(1, kStateBlockAddress, kStateBlockLength, a);
  const Bytes data{0xFF, 0xFF, 0xFD, 0x12};
  encode_write(2, 200, data, b);
  Bytes stream = bytes_of(a);
  stream.insert(stream.end(), b.bytes().begin(), b.bytes().end());
  PacketParser parser;
  std::vector<Bytes> params;
  for (const std::uint8_t byte : stream) {
    ASSERT_EQ(parser.feed(std::span<const std::uint8_t>(&byte, 1)), 1U);
    while (auto p = parser.next()) params.emplace_back(p->params.begin(), p->params.end());
  }
  ASSERT_EQ(params.size(), 2U);
  EXPECT_EQ(params[0], (Bytes{0x78, 0x00, 0x10, 0x00}));
  EXPECT_EQ(params[1], (Bytes{200, 0, 0xFF, 0xFF, 0xFD, 0x12}));
}

TEST(MotorParser, ResyncsAfterGarbageBadCrcAndBadLength) {
  PacketBuffer ping;
  encode_ping(1, ping);
  const Bytes good = bytes_of(ping);
  Bytes bad_crc = good;
  bad_crc.back() ^= 0x01;
  // A header with an absurd LEN, then the good packet right behind it.
  const Bytes bad_length{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0xFF};
  Bytes stream{0x00, 0x13, 0xFF, 0xFD, 0xFF};  // garbage, including a partial header
  stream.insert(stream.end(), good.begin(), good.end());
  stream.insert(stream.end(), bad_crc.begin(), bad_crc.end());
  stream.insert(stream.end(), bad_length.begin(), bad_length.end());
  stream.insert(stream.end(), good.begin(), good.end());
  // A truncated packet followed by a good one: the good one is found inside the "body".
  stream.insert(stream.end(), good.begin(), good.begin() + 6);
  stream.insert(stream.end(), good.begin(), good.end());
  PacketParser parser;
  const auto packets = parse_all(parser, stream, nullptr);
  EXPECT_EQ(packets.size(), 3U);
  EXPECT_EQ(parser.counters().bad_crc, 1U);
  EXPECT_EQ(parser.counters().malformed, 2U);  // LEN FFFF; the truncated header's LEN 0xFF03
  EXPECT_GT(parser.counters().garbage_bytes, 0U);
}

// Seeded random bytes, random chunking, with valid packets spliced in: never crashes, never
// over-reads, and every packet that follows clean bytes is still delivered.
TEST(MotorParser, RandomInputNeverCrashesAndValidPacketsSurvive) {
  std::mt19937 rng(20260101);
  PacketParser parser;
  std::size_t delivered_marked = 0, spliced = 0;
  for (int round = 0; round < 300; ++round) {
    Bytes stream(rng() % 3000);
    for (auto& b : stream) {
      const unsigned r = rng() % 16;  // bias towards header bytes to exercise framing
      b = r < 3 ? 0xFF : r < 5 ? 0xFD : r < 6 ? 0x00 : static_cast<std::uint8_t>(rng());
    }
    // A marked packet (ID 77) spliced in: a random frame reaching into it fails its CRC and
    // the parser resyncs one byte on, so it is found again.
    PacketBuffer marked;
    const Bytes data{0x4D, 0x41, 0x52, 0x4B};
    encode_write(77, 0x10, data, marked);
    const std::size_t at = stream.empty() ? 0 : rng() % stream.size();
    Bytes splice(8, 0x00);
    splice.insert(splice.end(), marked.bytes().begin(), marked.bytes().end());
    stream.insert(stream.begin() + static_cast<std::ptrdiff_t>(at), splice.begin(), splice.end());
    ++spliced;
    std::span<const std::uint8_t> rest(stream);
    while (!rest.empty()) {
      const std::size_t chunk = std::min<std::size_t>(rest.size(), 1 + rng() % 700);
      std::span<const std::uint8_t> piece = rest.first(chunk);
      while (!piece.empty()) {
        const std::size_t took = parser.feed(piece);
        piece = piece.subspan(took);
        while (auto p = parser.next()) {
          ASSERT_LE(p->params.size(), kMaxPacketBytes);
          if (p->id == 77 && p->params.size() == 6 && p->params[2] == 0x4D) ++delivered_marked;
        }
        ASSERT_TRUE(took > 0 || piece.empty());
      }
      rest = rest.subspan(chunk);
    }
    ASSERT_LE(parser.buffered(), kMaxPacketBytes);
  }
  EXPECT_EQ(delivered_marked, spliced);
}

}  // namespace
}  // namespace refmap::motor
