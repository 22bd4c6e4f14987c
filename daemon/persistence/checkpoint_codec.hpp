// Checkpoint files (format: docs/persistence.md): the SLAM stage's state (map, pose,
// trajectory), the detected objects and metadata, as bytes and back.
//
// Pure: no files, no clocks. The file is a header and sections {tag, length, payload, CRC-32};
// every length is checked against what is left before anything is allocated, so no input can
// crash the decoder, and each problem comes back as a typed error with its byte offset.
// Floats are stored as their bit patterns: a round trip is bit-identical.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline2d.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::persistence {

inline constexpr std::string_view kCheckpointMagic{"REFMAPCKP\0", 10};
// Version 2: tiles keyed by signed tile coordinates (a map without edges); version 1 files
// (tiles indexed in the fixed 2^size_exp map) are still read.
inline constexpr std::uint16_t kCheckpointVersion = 2;
inline constexpr std::uint16_t kOldestCheckpointVersion = 1;
inline constexpr std::size_t kCheckpointHeaderSize = 30;  // magic .. header CRC
inline constexpr std::size_t kSectionOverhead = 16;       // tag, length, CRC

// Bounds a file must respect before the decoder allocates for it: the initial tile table is
// 4^(size_exp - tile_exp) pointers, a tile 4^tile_exp cells; tiles lie within +-2^29 cells and
// the block table they span (a block: 32 x 32 tiles) holds at most 4^(size_exp - tile_exp) plus
// 1024 entries (8 KiB) per stored tile.
inline constexpr int kMaxSizeExp = 16;
inline constexpr int kMaxTileTableExp = 10;
inline constexpr int kMaxTileExp = 8;
inline constexpr std::int64_t kMaxTileCoordinate = std::int64_t{1} << 29;  // in cells
inline constexpr std::uint64_t kMaxTableTilesPerTile = 1024;

struct Checkpoint {
  pipeline::SlamState state;
  nlohmann::json objects = nlohmann::json::array();    // issue 6's detected objects
  nlohmann::json metadata = nlohmann::json::object();  // see checkpoint_metadata()
};

enum class CheckpointErrorKind : std::uint8_t {
  BadMagic,            // not a checkpoint
  UnsupportedVersion,  // a checkpoint of a format version this reader does not know
  Truncated,           // the bytes end inside the header or a section (at `offset`)
  CrcMismatch,         // the header's or a section's CRC fails
  InconsistentSizes,   // lengths or counts that contradict each other or the bounds
  Malformed,           // a section with a good CRC whose content is invalid (or missing)
  GeometryMismatch,    // intact, but the map's geometry differs from the configuration's
  IoError,             // the store could not read or write a file
};
std::string_view to_string(CheckpointErrorKind kind);

struct CheckpointError {
  CheckpointErrorKind kind = CheckpointErrorKind::Malformed;
  std::uint64_t offset = 0;  // byte offset where the problem starts
  std::string section;       // "header", "meta", "state", "grid", "trajectory", "objects", "file"
  std::string message;       // one line naming the offset and section
};

// A value or the error that prevented it (std::expected is C++23).
template <typename T>
class Expected {
 public:
  Expected(T value) : v_(std::in_place_index<0>, std::move(value)) {}                // NOLINT
  Expected(CheckpointError error) : v_(std::in_place_index<1>, std::move(error)) {}  // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() { return std::get<0>(v_); }
  const T& value() const { return std::get<0>(v_); }
  T& operator*() { return value(); }
  const T& operator*() const { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  const CheckpointError& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, CheckpointError> v_;
};

// The geometry a checkpoint must share with the configuration to be resumed: what decides
// which world point a cell is (size_exp only through the origin it resolves). Tuning (noise,
// weights, ...) may differ and follows the configuration after a resume.
struct GridGeometry {
  int size_exp = 0;
  int tile_exp = 0;
  float cell_size = 0.0f;
  int truncation_cells = 0;
  Eigen::Vector2f origin{0.0f, 0.0f};  // resolved: the corner of cell (0, 0)
  static GridGeometry of(const slam::TsdGrid& grid);
  static GridGeometry of(const slam::TsdGridOptions& options);  // resolves a NaN origin
  bool operator==(const GridGeometry& o) const;                 // bitwise on the floats
  std::string describe() const;
};

// {refmap_version, written_at (ISO 8601 UTC), written_at_unix_ns, scans, grid fingerprint}
// merged over `extra` (e.g. the mode and scene). The grid fingerprint is what
// GridGeometry holds, for people and tools; decoding trusts the grid section only.
nlohmann::json checkpoint_metadata(const pipeline::SlamState& state, std::int64_t written_unix_ns,
                                   const nlohmann::json& extra = nlohmann::json::object());

std::string encode_checkpoint(const pipeline::SlamState& state, const nlohmann::json& objects,
                              const nlohmann::json& metadata);

// The grid comes back with the options it was written with.
Expected<Checkpoint> decode_checkpoint(std::string_view bytes);
// The grid must have `expected`'s geometry (else GeometryMismatch) and comes back with
// `expected`'s options, so tuning changed in the configuration applies after a resume.
Expected<Checkpoint> decode_checkpoint(std::string_view bytes,
                                       const slam::TsdGridOptions& expected);

}  // namespace refmap::persistence
