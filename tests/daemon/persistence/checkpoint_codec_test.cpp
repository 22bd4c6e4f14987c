#include "daemon/persistence/checkpoint_codec.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <boost/crc.hpp>
#include <cstring>

#include "tests/daemon/persistence/persistence_support.hpp"
#include "tests/daemon/persistence/pipeline_runs.hpp"

namespace refmap::persistence {
namespace {

using testing::same_cells;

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

  // Only the allocated tiles are stored: header, sections, and per tile an index and cells.
  const std::size_t tile_bytes = 4 + 32 * 32 * 8;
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

  std::string v2 = bytes;
  v2[10] = 2;
  EXPECT_EQ(decode_checkpoint(v2).error().kind, CheckpointErrorKind::UnsupportedVersion);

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
