#include "daemon/persistence/checkpoint_codec.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <boost/crc.hpp>
#include <boost/endian/conversion.hpp>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <span>

#include "version/build_info.hpp"

namespace refmap::persistence {
namespace {

// ---- little-endian packing (the layout does not depend on the host) --------------------

template <typename T>
void put_le(std::string& out, T value) {
  std::array<unsigned char, sizeof(T)> b{};
  boost::endian::endian_store<T, sizeof(T), boost::endian::order::little>(b.data(), value);
  out.append(reinterpret_cast<const char*>(b.data()), b.size());
}

// A tile's cells are (f32 tsd, f32 weight) pairs, little-endian: on a little-endian host that
// is the memory layout of TsdCell, so whole tiles are copied at once (a map is megabytes).
constexpr bool kCellsAsInMemory = std::endian::native == std::endian::little &&
                                  sizeof(slam::TsdCell) == 8 && offsetof(slam::TsdCell, tsd) == 0 &&
                                  offsetof(slam::TsdCell, weight) == 4;
void put_f32(std::string& out, float v) { put_le<std::uint32_t>(out, std::bit_cast<std::uint32_t>(v)); }
void put_f64(std::string& out, double v) { put_le<std::uint64_t>(out, std::bit_cast<std::uint64_t>(v)); }

template <typename T>
T get_le(const char* in) {
  return boost::endian::endian_load<T, sizeof(T), boost::endian::order::little>(
      reinterpret_cast<const unsigned char*>(in));
}

std::uint32_t crc32(std::string_view bytes) {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

// ---- sections ------------------------------------------------------------------------------

constexpr std::uint32_t tag_of(const char (&s)[5]) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(s[0])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[3])) << 24;
}
constexpr std::uint32_t kMeta = tag_of("META");
constexpr std::uint32_t kState = tag_of("STAT");
constexpr std::uint32_t kGrid = tag_of("GRID");
constexpr std::uint32_t kTrajectory = tag_of("TRAJ");
constexpr std::uint32_t kObjects = tag_of("OBJS");
constexpr std::array<std::uint32_t, 5> kRequired{kMeta, kState, kGrid, kTrajectory, kObjects};

std::string section_name(std::uint32_t tag) {
  switch (tag) {
    case kMeta:
      return "meta";
    case kState:
      return "state";
    case kGrid:
      return "grid";
    case kTrajectory:
      return "trajectory";
    case kObjects:
      return "objects";
  }
  std::string s = "unknown section '";
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((tag >> (8 * i)) & 0xff);
    s.push_back(c >= 0x20 && c < 0x7f ? c : '?');
  }
  return s + "'";
}

constexpr std::size_t kStatePayload = 8 + 3 * 8;
constexpr std::size_t kGridHeader = 14 * 4;
constexpr std::size_t kTrajectoryEntry = 8 + 8 + 8 + 3 * 8 + 1;

void append_section(std::string& out, std::uint32_t tag, std::string_view payload) {
  const std::size_t start = out.size();
  put_le<std::uint32_t>(out, tag);
  put_le<std::uint64_t>(out, payload.size());
  out.append(payload);
  put_le<std::uint32_t>(out, crc32(std::string_view(out).substr(start)));
}

std::string dump_json(const nlohmann::json& j) {
  // Invalid UTF-8 in a string must not throw in the checkpointer: it is replaced.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string encode_state(const pipeline::SlamState& s) {
  std::string p;
  p.reserve(kStatePayload);
  put_le<std::uint64_t>(p, s.scans);
  put_f64(p, s.pose.x);
  put_f64(p, s.pose.y);
  put_f64(p, s.pose.yaw);
  return p;
}

std::string encode_grid(const slam::TsdGrid& g) {
  const slam::TsdGridOptions& o = g.options();
  const auto cells = static_cast<std::size_t>(g.tile_side()) * static_cast<std::size_t>(g.tile_side());
  std::string p;
  p.reserve(kGridHeader + g.allocated_tiles() * (8 + cells * 8));
  put_le<std::int32_t>(p, o.size_exp);
  put_le<std::int32_t>(p, o.tile_exp);
  put_le<std::int32_t>(p, o.truncation_cells);
  put_f32(p, o.cell_size);
  put_f32(p, o.noise);
  put_f32(p, o.max_weight);
  put_f32(p, o.range_weight_scale);
  put_f32(p, o.min_incidence_weight);
  put_f32(p, o.free_space_spacing_cells);
  put_f32(p, o.origin.x());
  put_f32(p, o.origin.y());
  put_f32(p, g.origin().x());
  put_f32(p, g.origin().y());
  put_le<std::uint32_t>(p, static_cast<std::uint32_t>(g.allocated_tiles()));
  g.for_each_tile([&](int tx, int ty, const slam::TsdCell* tile) {  // ascending (ty, tx)
    put_le<std::int32_t>(p, tx);
    put_le<std::int32_t>(p, ty);
    if constexpr (kCellsAsInMemory) {
      p.append(reinterpret_cast<const char*>(tile), cells * sizeof(slam::TsdCell));
    } else {
      for (std::size_t i = 0; i < cells; ++i) {
        put_f32(p, tile[i].tsd);
        put_f32(p, tile[i].weight);
      }
    }
  });
  return p;
}

std::string encode_trajectory(const std::vector<pipeline::TrajectoryEntry>& t) {
  std::string p;
  p.reserve(8 + t.size() * kTrajectoryEntry);
  put_le<std::uint64_t>(p, t.size());
  for (const pipeline::TrajectoryEntry& e : t) {
    put_le<std::uint64_t>(p, e.sequence);
    put_le<std::int64_t>(p, e.host_time_ns);
    put_le<std::uint64_t>(p, e.sensor_time_ms);
    put_f64(p, e.pose.x);
    put_f64(p, e.pose.y);
    put_f64(p, e.pose.yaw);
    p.push_back(e.accepted ? 1 : 0);
  }
  return p;
}

// ---- decoding ---------------------------------------------------------------------------

CheckpointError fail(CheckpointErrorKind kind, std::uint64_t offset, std::string section,
                     const std::string& what) {
  std::string message = "checkpoint " + std::string(to_string(kind)) + " at byte offset " +
                        std::to_string(offset) + " (" + section + "): " + what;
  return CheckpointError{kind, offset, std::move(section), std::move(message)};
}

// Reads a section payload front to back; the caller has checked the total length.
class Cursor {
 public:
  explicit Cursor(std::string_view bytes) : bytes_(bytes) {}
  std::size_t left() const { return bytes_.size() - pos_; }
  template <typename T>
  T le() {
    const T v = get_le<T>(bytes_.data() + pos_);
    pos_ += sizeof(T);
    return v;
  }
  float f32() { return std::bit_cast<float>(le<std::uint32_t>()); }
  void copy_to(char* out, std::size_t n) {
    std::memcpy(out, bytes_.data() + pos_, n);
    pos_ += n;
  }
  double f64() { return std::bit_cast<double>(le<std::uint64_t>()); }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

struct RawSection {
  std::uint64_t offset = 0;  // of the section's tag
  std::string_view payload;
  bool present = false;
};

std::optional<CheckpointError> decode_state(const RawSection& s, pipeline::SlamState& out) {
  if (s.payload.size() != kStatePayload) {
    return fail(CheckpointErrorKind::InconsistentSizes, s.offset, "state",
                "payload is " + std::to_string(s.payload.size()) + " bytes, expected " +
                    std::to_string(kStatePayload));
  }
  Cursor c(s.payload);
  out.scans = c.le<std::uint64_t>();
  out.pose.x = c.f64();
  out.pose.y = c.f64();
  out.pose.yaw = c.f64();
  return std::nullopt;
}

bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

std::optional<CheckpointError> decode_grid(const RawSection& s, std::uint16_t version,
                                           const slam::TsdGridOptions* expected,
                                           slam::TsdGrid& out) {
  const auto bad = [&](CheckpointErrorKind kind, const std::string& what) {
    return fail(kind, s.offset, "grid", what);
  };
  if (s.payload.size() < kGridHeader) {
    return bad(CheckpointErrorKind::InconsistentSizes,
               "payload is " + std::to_string(s.payload.size()) + " bytes, shorter than its " +
                   std::to_string(kGridHeader) + "-byte header");
  }
  Cursor c(s.payload);
  slam::TsdGridOptions o;
  o.size_exp = c.le<std::int32_t>();
  o.tile_exp = c.le<std::int32_t>();
  o.truncation_cells = c.le<std::int32_t>();
  o.cell_size = c.f32();
  o.noise = c.f32();
  o.max_weight = c.f32();
  o.range_weight_scale = c.f32();
  o.min_incidence_weight = c.f32();
  o.free_space_spacing_cells = c.f32();
  o.origin.x() = c.f32();
  o.origin.y() = c.f32();
  Eigen::Vector2f resolved;
  resolved.x() = c.f32();
  resolved.y() = c.f32();
  const std::uint32_t count = c.le<std::uint32_t>();

  // Bounds first: nothing is allocated for a geometry this reader would not build.
  if (o.size_exp < 1 || o.size_exp > kMaxSizeExp || o.tile_exp < 0 || o.tile_exp > kMaxTileExp ||
      o.tile_exp > o.size_exp || o.size_exp - o.tile_exp > kMaxTileTableExp) {
    return bad(CheckpointErrorKind::InconsistentSizes,
               "map size 2^" + std::to_string(o.size_exp) + " cells in tiles of 2^" +
                   std::to_string(o.tile_exp) + " is outside the supported bounds");
  }
  if (!(o.cell_size > 0.0f) || !std::isfinite(o.cell_size) || o.truncation_cells < 1 ||
      !std::isfinite(resolved.x()) || !std::isfinite(resolved.y())) {
    return bad(CheckpointErrorKind::Malformed, "invalid cell size, truncation or origin");
  }
  const GridGeometry stored{o.size_exp, o.tile_exp, o.cell_size, o.truncation_cells, resolved};
  if (expected) {
    const GridGeometry want = GridGeometry::of(*expected);
    if (!(stored == want)) {
      return bad(CheckpointErrorKind::GeometryMismatch,
                 "the map is " + stored.describe() + ", the configuration wants " + want.describe());
    }
  } else if (!(GridGeometry::of(o) == stored)) {
    return bad(CheckpointErrorKind::Malformed, "the configured origin does not give the stored one");
  }

  // Version 1 named a tile by its index in the fixed table of the 2^size_exp map,
  // ty * n + tx; version 2 by its signed tile coordinates (the map grows in any direction).
  const std::uint64_t n = std::uint64_t{1} << (o.size_exp - o.tile_exp);
  const std::uint64_t cells = std::uint64_t{1} << (2 * o.tile_exp);
  const std::uint64_t key_bytes = version == 1 ? 4 : 8;
  const std::uint64_t tile_bytes = key_bytes + cells * 8;
  if ((version == 1 && count > n * n) || c.left() != count * tile_bytes) {
    return bad(CheckpointErrorKind::InconsistentSizes,
               std::to_string(count) + " tiles of " + std::to_string(tile_bytes) +
                   " bytes do not fill the " + std::to_string(c.left()) + " bytes left");
  }
  const auto tile_at = [&](std::uint32_t k) {
    const char* at = s.payload.data() + kGridHeader + k * tile_bytes;
    if (version == 1) {
      const auto index = get_le<std::uint32_t>(at);
      return std::array<std::int64_t, 2>{static_cast<std::int64_t>(index % n),
                                         static_cast<std::int64_t>(index / n)};
    }
    return std::array<std::int64_t, 2>{get_le<std::int32_t>(at), get_le<std::int32_t>(at + 4)};
  };
  // Ascending (ty, tx) as written, within the index range and a tile table the tiles justify:
  // a repeated or wild position is damage the CRC missed, refused before allocating.
  const std::int64_t limit = kMaxTileCoordinate >> o.tile_exp;
  std::array<std::int64_t, 4> box{0, 0, static_cast<std::int64_t>(n) - 1,
                                  static_cast<std::int64_t>(n) - 1};
  for (std::uint32_t k = 0; k < count; ++k) {
    const auto t = tile_at(k);
    const bool ordered = k == 0 || [&] {
      const auto p = tile_at(k - 1);
      return t[1] > p[1] || (t[1] == p[1] && t[0] > p[0]);
    }();
    if (!ordered || (version == 1 && t[1] >= static_cast<std::int64_t>(n)) || t[0] < -limit ||
        t[0] >= limit || t[1] < -limit || t[1] >= limit) {
      return bad(CheckpointErrorKind::Malformed,
                 "tile " + std::to_string(k) + " at (" + std::to_string(t[0]) + ", " +
                     std::to_string(t[1]) + ") is out of order or out of range");
    }
    box = {std::min(box[0], t[0]), std::min(box[1], t[1]), std::max(box[2], t[0]),
           std::max(box[3], t[1])};
  }
  // The grid's table holds one entry per block of 32 x 32 tiles (slam/tsd_grid.hpp).
  const auto table = static_cast<std::uint64_t>((box[2] >> 5) - (box[0] >> 5) + 1) *
                     static_cast<std::uint64_t>((box[3] >> 5) - (box[1] >> 5) + 1);
  if (table > n * n + kMaxTableTilesPerTile * count) {
    return bad(CheckpointErrorKind::InconsistentSizes, std::to_string(count) +
                                                           " tiles spread over a table of " +
                                                           std::to_string(table) + " blocks");
  }
  slam::TsdGrid grid(expected ? *expected : o);
  const auto refused = [&] {
    return bad(CheckpointErrorKind::GeometryMismatch,
               "the map of " + std::to_string(count) +
                   " tiles exceeds the configured memory cap (" +
                   std::to_string(grid.options().max_bytes) + " bytes)");
  };
  if (!grid.reserve_tiles(static_cast<int>(box[0]), static_cast<int>(box[1]),
                          static_cast<int>(box[2]), static_cast<int>(box[3]))) {
    return refused();
  }
  for (std::uint32_t k = 0; k < count; ++k) {
    const auto t = tile_at(k);
    c.le<std::uint32_t>();
    if (version != 1) c.le<std::uint32_t>();
    slam::TsdCell* tile = grid.mutable_tile(static_cast<int>(t[0]), static_cast<int>(t[1]));
    if (tile == nullptr) return refused();
    if constexpr (kCellsAsInMemory) {
      c.copy_to(reinterpret_cast<char*>(tile), cells * sizeof(slam::TsdCell));
    } else {
      for (std::uint64_t i = 0; i < cells; ++i) {
        tile[i].tsd = c.f32();
        tile[i].weight = c.f32();
      }
    }
  }
  out = std::move(grid);
  return std::nullopt;
}

std::optional<CheckpointError> decode_trajectory(const RawSection& s,
                                                 std::vector<pipeline::TrajectoryEntry>& out) {
  if (s.payload.size() < 8) {
    return fail(CheckpointErrorKind::InconsistentSizes, s.offset, "trajectory",
                "payload shorter than its entry count");
  }
  Cursor c(s.payload);
  const std::uint64_t count = c.le<std::uint64_t>();
  if (count > c.left() / kTrajectoryEntry || c.left() != count * kTrajectoryEntry) {
    return fail(CheckpointErrorKind::InconsistentSizes, s.offset, "trajectory",
                std::to_string(count) + " entries of " + std::to_string(kTrajectoryEntry) +
                    " bytes do not fill the " + std::to_string(c.left()) + " bytes left");
  }
  out.clear();
  out.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    pipeline::TrajectoryEntry e;
    e.sequence = c.le<std::uint64_t>();
    e.host_time_ns = c.le<std::int64_t>();
    e.sensor_time_ms = c.le<std::uint64_t>();
    e.pose.x = c.f64();
    e.pose.y = c.f64();
    e.pose.yaw = c.f64();
    const auto accepted = c.le<std::uint8_t>();
    if (accepted > 1) {
      return fail(CheckpointErrorKind::Malformed, s.offset, "trajectory",
                  "entry " + std::to_string(i) + " has accepted = " + std::to_string(accepted));
    }
    e.accepted = accepted == 1;
    out.push_back(e);
  }
  return std::nullopt;
}

std::optional<CheckpointError> decode_json(const RawSection& s, const std::string& name,
                                           nlohmann::json& out) {
  out = nlohmann::json::parse(s.payload.begin(), s.payload.end(), nullptr, /*allow_exceptions=*/false);
  if (out.is_discarded()) {
    return fail(CheckpointErrorKind::Malformed, s.offset, name, "payload is not valid JSON");
  }
  return std::nullopt;
}

std::string utc_iso8601(std::int64_t unix_ns) {
  const std::time_t secs = static_cast<std::time_t>(unix_ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  std::array<char, 32> buf{};
  const std::size_t n = std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%S", &tm);
  const auto ms = static_cast<int>((unix_ns / 1'000'000) % 1000);
  std::array<char, 8> frac{};
  std::snprintf(frac.data(), frac.size(), ".%03dZ", ms < 0 ? 0 : ms);
  return std::string(buf.data(), n) + frac.data();
}

Expected<Checkpoint> decode(std::string_view bytes, const slam::TsdGridOptions* expected) {
  using K = CheckpointErrorKind;
  // Header: magic, then version (a later version may lay the rest out differently), then
  // length and CRC.
  const std::size_t magic_seen = std::min(bytes.size(), kCheckpointMagic.size());
  if (bytes.substr(0, magic_seen) != kCheckpointMagic.substr(0, magic_seen)) {
    return fail(K::BadMagic, 0, "header", "not a refmap checkpoint: the magic \"REFMAPCKP\\0\" is missing");
  }
  if (bytes.size() < 12) {
    return fail(K::Truncated, 0, "header", "the file ends inside the header (" + std::to_string(bytes.size()) + " bytes)");
  }
  const auto version = get_le<std::uint16_t>(bytes.data() + 10);
  if (version < kOldestCheckpointVersion || version > kCheckpointVersion) {
    return fail(K::UnsupportedVersion, 10, "header",
                "format version " + std::to_string(version) +
                    " is not supported (this reader knows versions " +
                    std::to_string(kOldestCheckpointVersion) + " to " +
                    std::to_string(kCheckpointVersion) + ")");
  }
  if (bytes.size() < kCheckpointHeaderSize) {
    return fail(K::Truncated, 0, "header", "the file ends inside the header (" + std::to_string(bytes.size()) + " bytes)");
  }
  if (get_le<std::uint32_t>(bytes.data() + 26) != crc32(bytes.substr(0, 26))) {
    return fail(K::CrcMismatch, 0, "header", "header CRC mismatch");
  }
  const auto section_count = get_le<std::uint32_t>(bytes.data() + 14);
  const auto total = get_le<std::uint64_t>(bytes.data() + 18);
  if (bytes.size() > total) {
    return fail(K::InconsistentSizes, total, "file",
                std::to_string(bytes.size() - total) + " bytes after the end the header gives (" +
                    std::to_string(total) + ")");
  }

  if (bytes.size() < total) {
    // Cut short: name the section the cut falls in, from the section headers alone (no CRC
    // work, so checking every truncation length stays cheap).
    std::uint64_t at = kCheckpointHeaderSize;
    std::string name = "section 0";
    for (std::uint32_t k = 0; k < section_count && bytes.size() - at >= 12; ++k) {
      const auto length = get_le<std::uint64_t>(bytes.data() + at + 4);
      name = section_name(get_le<std::uint32_t>(bytes.data() + at));
      if (length > bytes.size() - at - 12 || bytes.size() - at - 12 - length < 4) break;
      at += length + kSectionOverhead;
      name = "section " + std::to_string(k + 1);
    }
    return fail(K::Truncated, at, name,
                "the file ends at byte " + std::to_string(bytes.size()) + ", the header gives " +
                    std::to_string(total) + " bytes");
  }

  std::array<RawSection, kRequired.size()> found{};
  std::uint64_t pos = kCheckpointHeaderSize;
  for (std::uint32_t k = 0; k < section_count; ++k) {
    const std::uint64_t left = bytes.size() - pos;
    if (left < 12) {
      return fail(K::InconsistentSizes, pos, "section " + std::to_string(k),
                  "the header announces " + std::to_string(section_count) + " sections, the file ends after " +
                      std::to_string(k));
    }
    const auto tag = get_le<std::uint32_t>(bytes.data() + pos);
    const auto length = get_le<std::uint64_t>(bytes.data() + pos + 4);
    const std::string name = section_name(tag);
    if (left < kSectionOverhead || length > left - kSectionOverhead) {
      return fail(K::InconsistentSizes, pos, name,
                  "the section needs " + std::to_string(length) + " + " + std::to_string(kSectionOverhead) +
                      " bytes, " + std::to_string(left) + " are left");
    }
    const std::string_view whole = bytes.substr(pos, 12 + length);
    if (get_le<std::uint32_t>(bytes.data() + pos + 12 + length) != crc32(whole)) {
      return fail(K::CrcMismatch, pos, name, "CRC mismatch in section " + name);
    }
    for (std::size_t r = 0; r < kRequired.size(); ++r) {
      if (kRequired[r] != tag) continue;
      if (found[r].present) return fail(K::Malformed, pos, name, "section " + name + " appears twice");
      found[r] = RawSection{pos, whole.substr(12), true};
    }
    // Intact sections of an unknown tag are skipped: later writers may add some.
    pos += length + kSectionOverhead;
  }
  if (pos != total) {
    return fail(K::InconsistentSizes, pos, "file",
                "the sections end at byte " + std::to_string(pos) + ", the header gives " + std::to_string(total));
  }
  for (std::size_t r = 0; r < kRequired.size(); ++r) {
    if (!found[r].present) return fail(K::Malformed, pos, section_name(kRequired[r]), "section missing");
  }

  Checkpoint out;
  if (auto e = decode_json(found[0], "meta", out.metadata)) return *e;
  if (auto e = decode_state(found[1], out.state)) return *e;
  if (auto e = decode_grid(found[2], version, expected, out.state.grid)) return *e;
  if (auto e = decode_trajectory(found[3], out.state.trajectory)) return *e;
  if (auto e = decode_json(found[4], "objects", out.objects)) return *e;
  return out;
}

}  // namespace

std::string_view to_string(CheckpointErrorKind kind) {
  switch (kind) {
    case CheckpointErrorKind::BadMagic:
      return "bad_magic";
    case CheckpointErrorKind::UnsupportedVersion:
      return "unsupported_version";
    case CheckpointErrorKind::Truncated:
      return "truncated";
    case CheckpointErrorKind::CrcMismatch:
      return "crc_mismatch";
    case CheckpointErrorKind::InconsistentSizes:
      return "inconsistent_sizes";
    case CheckpointErrorKind::Malformed:
      return "malformed";
    case CheckpointErrorKind::GeometryMismatch:
      return "geometry_mismatch";
    case CheckpointErrorKind::IoError:
      return "io_error";
  }
  return "unknown";
}

GridGeometry GridGeometry::of(const slam::TsdGrid& grid) {
  const auto& o = grid.options();
  return {o.size_exp, o.tile_exp, o.cell_size, o.truncation_cells, grid.origin()};
}

GridGeometry GridGeometry::of(const slam::TsdGridOptions& o) {
  GridGeometry g{o.size_exp, o.tile_exp, o.cell_size, o.truncation_cells, o.origin};
  // As TsdGrid resolves it, without building one (its tile table may be large).
  if (!std::isfinite(g.origin.x()) || !std::isfinite(g.origin.y())) {
    const int side = o.size_exp >= 0 && o.size_exp < 31 ? 1 << o.size_exp : 0;
    g.origin = Eigen::Vector2f::Constant(-0.5f * static_cast<float>(side) * o.cell_size);
  }
  return g;
}

bool GridGeometry::operator==(const GridGeometry& o) const {
  // size_exp is only the initial extent: what matters is where it put the origin.
  return tile_exp == o.tile_exp && truncation_cells == o.truncation_cells &&
         same_bits(cell_size, o.cell_size) && same_bits(origin.x(), o.origin.x()) &&
         same_bits(origin.y(), o.origin.y());
}

std::string GridGeometry::describe() const {
  std::array<char, 160> buf{};
  std::snprintf(buf.data(), buf.size(),
                "2^%d cells of %.4g m in tiles of 2^%d, truncation %d cells, origin (%.4g, %.4g) m",
                size_exp, static_cast<double>(cell_size), tile_exp, truncation_cells,
                static_cast<double>(origin.x()), static_cast<double>(origin.y()));
  return buf.data();
}

nlohmann::json checkpoint_metadata(const pipeline::SlamState& state, std::int64_t written_unix_ns,
                                   const nlohmann::json& extra) {
  nlohmann::json m = extra.is_object() ? extra : nlohmann::json::object();
  const GridGeometry g = GridGeometry::of(state.grid);
  m["refmap_version"] = std::string(build::info().version);
  m["written_at"] = utc_iso8601(written_unix_ns);
  m["written_at_unix_ns"] = written_unix_ns;
  m["scans"] = state.scans;
  m["trajectory_entries"] = state.trajectory.size();
  m["grid"] = {{"size_exp", g.size_exp},
               {"tile_exp", g.tile_exp},
               {"cell_size_m", g.cell_size},
               {"truncation_cells", g.truncation_cells},
               {"origin_m", {g.origin.x(), g.origin.y()}},
               {"allocated_tiles", state.grid.allocated_tiles()}};
  return m;
}

std::string encode_checkpoint(const pipeline::SlamState& state, const nlohmann::json& objects,
                              const nlohmann::json& metadata) {
  const std::array<std::pair<std::uint32_t, std::string>, 5> sections{{
      {kMeta, dump_json(metadata)},
      {kState, encode_state(state)},
      {kGrid, encode_grid(state.grid)},
      {kTrajectory, encode_trajectory(state.trajectory)},
      {kObjects, dump_json(objects)},
  }};
  std::uint64_t total = kCheckpointHeaderSize;
  for (const auto& [tag, payload] : sections) total += kSectionOverhead + payload.size();
  std::string out;
  out.reserve(total);
  out.append(kCheckpointMagic);
  put_le<std::uint16_t>(out, kCheckpointVersion);
  put_le<std::uint16_t>(out, 0);  // flags, reserved
  put_le<std::uint32_t>(out, static_cast<std::uint32_t>(sections.size()));
  put_le<std::uint64_t>(out, total);
  put_le<std::uint32_t>(out, crc32(out));
  for (const auto& [tag, payload] : sections) append_section(out, tag, payload);
  return out;
}

Expected<Checkpoint> decode_checkpoint(std::string_view bytes) { return decode(bytes, nullptr); }

Expected<Checkpoint> decode_checkpoint(std::string_view bytes, const slam::TsdGridOptions& expected) {
  return decode(bytes, &expected);
}

}  // namespace refmap::persistence
