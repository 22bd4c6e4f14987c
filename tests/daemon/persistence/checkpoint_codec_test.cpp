#include "daemon/persistence/checkpoint_codec.hpp"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <boost/crc.hpp>
#include <cstring>

#include "tests/daemon/persistence/persistence_support.hpp"
#include "tests/daemon/persistence/pipeline_runs.hpp"

namespace refmap::persistence {
namespace {

using testing::same_cells;

std::uint32_t crc_of(std::string_view bytes) {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

template <typename T>
T read_le(const std::string& b, std::size_t at) {
  T v{};
  std::memcpy(&v, b.data() + at, sizeof(T));  // little-endian host (x86-64, as the CI)
  return v;
}

template <typename T>
void write_le(std::string& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof(T));
}

// The same checkpoint as version 1 wrote it (docs/persistence.md, before issue 14): each tile
// keyed by u32 ty * n + tx in the fixed table of n = 2^(size_exp - tile_exp) tiles a side.
std::string as_version_1(const std::string& v2, int n) {
  const std::size_t header = kCheckpointHeaderSize;
  const std::uint32_t sections = read_le<std::uint32_t>(v2, 14);
  std::string out = v2.substr(0, header);
  std::size_t at = header;
  for (std::uint32_t k = 0; k < sections; ++k) {
    const auto tag = read_le<std::uint32_t>(v2, at);
    const auto length = read_le<std::uint64_t>(v2, at + 4);
    std::string payload = v2.substr(at + 12, length);
    if (std::memcmp(&tag, "GRID", 4) == 0) {
      const std::size_t grid_header = 14 * 4, cells = 32 * 32 * 8;
      std::string p = payload.substr(0, grid_header);
      for (std::size_t t = grid_header; t < payload.size(); t += 8 + cells) {
        const auto tx = read_le<std::int32_t>(payload, t),
                   ty = read_le<std::int32_t>(payload, t + 4);
        std::string index(4, '\0');
        write_le<std::uint32_t>(index, 0, static_cast<std::uint32_t>(ty * n + tx));
        p += index + payload.substr(t + 8, cells);
      }
      payload = p;
    }
    std::string section(12, '\0');
    write_le<std::uint32_t>(section, 0, tag);
    write_le<std::uint64_t>(section, 4, payload.size());
    section += payload;
    std::string crc(4, '\0');
    write_le<std::uint32_t>(crc, 0, crc_of(section));
    out += section + crc;
    at += 12 + length + 4;
  }
  write_le<std::uint16_t>(out, 10, 1);
  write_le<std::uint64_t>(out, 18, out.size());
  write_le<std::uint32_t>(out, 26, crc_of(std::string_view(out).substr(0, 26)));
  return out;
}

void expect_same_state(const pipeline::SlamState& a, const pipeline::SlamState& b) {
  EXPECT_EQ(a.scans, b.scans);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.pose.x), std::bit_cast<std::uint64_t>(b.pose.x));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.pose.y), std::bit_cast<std::uint64_t>(b.pose.y));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.pose.yaw), std::bit_cast<std::uint64_t>(b.pose.yaw));
  EXPECT_EQ(a.grid.allocated_tiles(), b.grid.allocated_tiles());
  EXPECT_TRUE(same_cells(a.grid, b.grid));
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    SCOPED_TRACE("trajectory entry " + std::to_string(i));
    EXPECT_EQ(a.trajectory[i].sequence, b.trajectory[i].sequence);
    EXPECT_EQ(a.trajectory[i].host_time_ns, b.trajectory[i].host_time_ns);
    EXPECT_EQ(a.trajectory[i].sensor_time_ms, b.trajectory[i].sensor_time_ms);
    EXPECT_EQ(a.trajectory[i].pose.x, b.trajectory[i].pose.x);
    EXPECT_EQ(a.trajectory[i].pose.y, b.trajectory[i].pose.y);
    EXPECT_EQ(a.trajectory[i].pose.yaw, b.trajectory[i].pose.yaw);
    EXPECT_EQ(a.trajectory[i].accepted, b.trajectory[i].accepted);
  }
}

class CheckpointCodec : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // A real map: 80 scans of the office-mirror scene through the real pipeline.
    const auto scans = testing::office_scans(80);
    shared_ = testing::office_state(scans, 80);
  }
  static void TearDownTestSuite() { shared_.reset(); }
  static const pipeline::SlamState& state() { return *shared_; }
  static inline std::shared_ptr<const pipeline::SlamState> shared_;
};

TEST_F(CheckpointCodec, RoundTripOfARealMapIsBitIdentical) {
  ASSERT_NE(shared_, nullptr);
  ASSERT_EQ(state().scans, 80u);
  ASSERT_EQ(state().trajectory.size(), 80u);
  ASSERT_GT(state().grid.allocated_tiles(), 10u);
  const nlohmann::json objects = nlohmann::json::array({{{"id", 1}, {"kind", "glass"}}});
  const nlohmann::json meta = checkpoint_metadata(state(), 1'700'000'000'123'000'000, {{"mode", "sim"}});
  const std::string bytes = encode_checkpoint(state(), objects, meta);

  // Only the allocated tiles are stored: header, sections, and per tile its position and cells.
  const std::size_t tile_bytes = 8 + 32 * 32 * 8;
  EXPECT_GT(bytes.size(), state().grid.allocated_tiles() * tile_bytes);
  EXPECT_LT(bytes.size(), state().grid.allocated_tiles() * tile_bytes + 80 * 49 + 4096);

  const Expected<Checkpoint> decoded = decode_checkpoint(bytes, state().grid.options());
  ASSERT_TRUE(decoded) << decoded.error().message;
  expect_same_state(decoded->state, state());
  EXPECT_EQ(decoded->objects, objects);
  EXPECT_EQ(decoded->metadata, meta);
  EXPECT_EQ(decoded->metadata["mode"], "sim");
  EXPECT_EQ(decoded->metadata["written_at"], "2023-11-14T22:13:20.123Z");
  EXPECT_EQ(decoded->metadata["grid"]["size_exp"], slam::TsdGridOptions{}.size_exp);
  EXPECT_EQ(decoded->metadata["scans"], 80);
  // Encoding the decoded checkpoint gives the same bytes again.
  EXPECT_EQ(encode_checkpoint(decoded->state, decoded->objects, decoded->metadata), bytes);
}

TEST_F(CheckpointCodec, DecodingWithoutExpectationKeepsTheStoredOptions) {
  pipeline::SlamState s = testing::synthetic_state(7);
  slam::TsdGridOptions o;
  o.noise = 0.04f;
  o.max_weight = 12.0f;
  o.origin = {-3.0f, -7.5f};
  slam::TsdGrid grid(o);
  *grid.mutable_tile(3, 4) = slam::TsdCell{-0.25f, 3.5f};
  s.grid = grid;
  const Expected<Checkpoint> d = decode_checkpoint(encode_checkpoint(s, nlohmann::json::array(), {}));
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(d->state.grid.options().noise, 0.04f);
  EXPECT_EQ(d->state.grid.options().max_weight, 12.0f);
  EXPECT_EQ(d->state.grid.origin(), Eigen::Vector2f(-3.0f, -7.5f));
  EXPECT_TRUE(same_cells(d->state.grid, s.grid));
  // With an expectation of the same geometry, tuning follows the expectation.
  slam::TsdGridOptions tuned = o;
  tuned.noise = 0.06f;
  const Expected<Checkpoint> t = decode_checkpoint(encode_checkpoint(s, {}, {}), tuned);
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_EQ(t->state.grid.options().noise, 0.06f);
  EXPECT_TRUE(same_cells(t->state.grid, s.grid));
}

TEST_F(CheckpointCodec, RoundTripOfAGrownMapIsBitIdentical) {
  // Tiles far outside the initial 51.2 m extent in every direction: 700 m east, 900 m west,
  // 500 m south (tile coordinates of 0.8 m, the initial extent being tiles 0..63).
  pipeline::SlamState s = testing::synthetic_state(5);
  const std::array<std::array<int, 2>, 4> far{{{-1125, 40}, {875, -625}, {10, -600}, {900, 700}}};
  for (const auto& [tx, ty] : far) {
    slam::TsdCell* tile = s.grid.mutable_tile(tx, ty);
    ASSERT_NE(tile, nullptr);
    for (int c = 0; c < 32 * 32; ++c)
      tile[c] = {static_cast<float>(c % 17) / 17.0f - 0.5f, 1.0f + c % 5};
  }
  const std::string bytes = encode_checkpoint(s, nlohmann::json::array(), {});
  const Expected<Checkpoint> d = decode_checkpoint(bytes, s.grid.options());
  ASSERT_TRUE(d) << d.error().message;
  expect_same_state(d->state, s);
  for (const auto& [tx, ty] : far)
    EXPECT_NE(d->state.grid.tile(tx, ty), nullptr) << tx << ", " << ty;
  EXPECT_EQ(d->state.grid.explored_extent_m(), s.grid.explored_extent_m());
  // The decoded map's memory is its tiles, blocks and block table, not a dense table of the
  // 1.6 km x 1.1 km box (2,000 x 1,300 tile pointers would be 21 MB).
  EXPECT_LT(d->state.grid.memory_bytes(),
            d->state.grid.allocated_tiles() * 2 * 32 * 32 * 8 + 64 * 1024);
}

TEST_F(CheckpointCodec, Version1FilesAreStillRead) {
  // A version 1 file of a real map (the office run: all of it within the old fixed map).
  const std::string v2 = encode_checkpoint(state(), nlohmann::json::array(), {});
  const std::string v1 = as_version_1(v2, 64);
  ASSERT_EQ(v1[10], 1);
  ASSERT_EQ(v1.size() + state().grid.allocated_tiles() * 4, v2.size());
  const Expected<Checkpoint> d = decode_checkpoint(v1, state().grid.options());
  ASSERT_TRUE(d) << d.error().message;
  expect_same_state(d->state, state());
  // Written again, it is a version 2 file of the same map.
  EXPECT_EQ(encode_checkpoint(d->state, nlohmann::json::array(), {}), v2);
}

TEST_F(CheckpointCodec, AMapLargerThanTheConfiguredCapIsRefusedWithItsReason) {
  const std::string bytes = encode_checkpoint(state(), nlohmann::json::array(), {});
  slam::TsdGridOptions capped = state().grid.options();
  capped.max_bytes = state().grid.memory_bytes() / 2;
  const Expected<Checkpoint> d = decode_checkpoint(bytes, capped);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().kind, CheckpointErrorKind::GeometryMismatch);
  EXPECT_NE(d.error().message.find("memory cap"), std::string::npos) << d.error().message;
}

TEST_F(CheckpointCodec, EveryTruncationIsReportedAsTruncatedWithItsOffset) {
  const std::string bytes = encode_checkpoint(state(), nlohmann::json::array(), {{"k", "v"}});
  std::size_t in_grid = 0;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const Expected<Checkpoint> d = decode_checkpoint(std::string_view(bytes).substr(0, n));
    ASSERT_FALSE(d) << "length " << n;
    ASSERT_EQ(d.error().kind, CheckpointErrorKind::Truncated) << "length " << n << ": " << d.error().message;
    ASSERT_LE(d.error().offset, n);
    if (d.error().section == "grid") ++in_grid;
  }
  // Most of the file is the grid section: most cuts fall there, and say so.
  EXPECT_GT(in_grid, bytes.size() / 2);
  const Expected<Checkpoint> d = decode_checkpoint(std::string_view(bytes).substr(0, bytes.size() - 1));
  EXPECT_NE(d.error().message.find("truncated at byte offset"), std::string::npos) << d.error().message;
}

TEST_F(CheckpointCodec, EveryFlippedByteIsDetected) {
  // A small state so that all offsets can be tried: every byte of header, sections and CRCs.
  pipeline::SlamState s;
  s.scans = 3;
  *s.grid.mutable_tile(5, 6) = slam::TsdCell{0.5f, 1.0f};
  s.trajectory.push_back({1, 2, 3, {0.1, 0.2, 0.3}, true});
  const std::string bytes = encode_checkpoint(s, nlohmann::json::array({1, 2}), {{"a", 1}});
  std::size_t crc_named = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (const unsigned char mask : {0x01, 0x80, 0xff}) {
      std::string damaged = bytes;
      damaged[i] = static_cast<char>(damaged[i] ^ mask);
      const Expected<Checkpoint> d = decode_checkpoint(damaged);
      ASSERT_FALSE(d) << "byte " << i << " ^ " << int{mask};
      if (d.error().kind == CheckpointErrorKind::CrcMismatch) ++crc_named;
    }
  }
  EXPECT_GT(crc_named, bytes.size() * 2);  // most flips land in a payload and fail its CRC

  // A flip inside the grid's cells names the grid section.
  std::string damaged = bytes;
  const std::size_t at = damaged.size() / 2;
  damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
  const Expected<Checkpoint> d = decode_checkpoint(damaged);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().kind, CheckpointErrorKind::CrcMismatch);
  EXPECT_EQ(d.error().section, "grid");
  EXPECT_NE(d.error().message.find("CRC mismatch in section grid"), std::string::npos);
}

TEST_F(CheckpointCodec, TypedErrors) {
  pipeline::SlamState s = testing::synthetic_state(3);
  const std::string bytes = encode_checkpoint(s, nlohmann::json::array(), {});

  EXPECT_EQ(decode_checkpoint("P5\n640 480\n255\n").error().kind, CheckpointErrorKind::BadMagic);

  std::string v3 = bytes;
  v3[10] = 3;
  EXPECT_EQ(decode_checkpoint(v3).error().kind, CheckpointErrorKind::UnsupportedVersion);
  std::string v0 = bytes;
  v0[10] = 0;
  EXPECT_EQ(decode_checkpoint(v0).error().kind, CheckpointErrorKind::UnsupportedVersion);

  std::string trailing = bytes + "x";
  const Expected<Checkpoint> t = decode_checkpoint(trailing);
  EXPECT_EQ(t.error().kind, CheckpointErrorKind::InconsistentSizes);
  EXPECT_EQ(t.error().offset, bytes.size());

  slam::TsdGridOptions finer;
  finer.cell_size = 0.015f;
  const Expected<Checkpoint> g = decode_checkpoint(bytes, finer);
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().kind, CheckpointErrorKind::GeometryMismatch);
  EXPECT_EQ(g.error().section, "grid");
  EXPECT_NE(g.error().message.find("0.015"), std::string::npos) << g.error().message;

  slam::TsdGridOptions moved;
  moved.origin = {0.0f, 0.0f};
  EXPECT_EQ(decode_checkpoint(bytes, moved).error().kind, CheckpointErrorKind::GeometryMismatch);
  slam::TsdGridOptions smaller;
  smaller.size_exp = 10;
  EXPECT_EQ(decode_checkpoint(bytes, smaller).error().kind, CheckpointErrorKind::GeometryMismatch);
  slam::TsdGridOptions retuned;
  retuned.noise = 0.07f;  // tuning, not geometry
  EXPECT_TRUE(decode_checkpoint(bytes, retuned));
}

TEST_F(CheckpointCodec, ImpossibleSizesAreRefusedBeforeAllocating) {
  // A grid section claiming a 2^30 map, with a correct CRC (a buggy or hostile writer).
  pipeline::SlamState s;
  std::string bytes = encode_checkpoint(s, nlohmann::json::array(), {});
  // Find the grid section: tag "GRID".
  const std::size_t at = bytes.find("GRID");
  ASSERT_NE(at, std::string::npos);
  bytes[at + 12] = 30;  // size_exp
  // Recompute the section CRC so that only the content is wrong.
  const std::uint64_t length = static_cast<unsigned char>(bytes[at + 4]);
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data() + at, 12 + length);
  const std::uint32_t c = crc.checksum();
  for (int i = 0; i < 4; ++i) bytes[at + 12 + length + i] = static_cast<char>((c >> (8 * i)) & 0xff);
  const Expected<Checkpoint> d = decode_checkpoint(bytes);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().kind, CheckpointErrorKind::InconsistentSizes) << d.error().message;
}

}  // namespace
}  // namespace refmap::persistence
