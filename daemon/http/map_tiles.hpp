// The WebSocket's "map_tiles" frames (docs/api.md): after a first whole map, a client that asked
// for tiles (/api/v1/live?map=tiles) gets only the square tiles of the map image that changed
// since the version it last received, instead of the whole PNG again.
//
// Tiles are anchored to the world's cell lattice, not to the image: when the map grows (its
// origin moves), a tile that did not change keeps its content, so growth costs only the new
// area. Server thread only; pure apart from PNG encoding.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "daemon/http/map_encoding.hpp"

namespace refmap::daemon::http {

class MapTileTracker {
 public:
  // Image pixels per tile side: 64 cells are 3.2 m at 5 cm, 1.6 m at the TSD grid's 2.5 cm; a
  // frame of one changed tile is a few hundred bytes.
  static constexpr int kTilePixels = 64;

  // Compares `map`'s image with the one observed before and dates every changed tile with the
  // map's version. Same snapshot again: nothing. A map of another resolution or lattice, or an
  // older version (a restarted pipeline counts from 1 again), starts a new epoch: older bases
  // are then no longer known and their clients get a whole map.
  void observe(MapEncodings& map);

  // Whether a client holding `base` (a version observed in this epoch) can be brought to the
  // current map with tiles.
  bool can_update(std::uint64_t epoch, std::uint64_t base) const;
  // {"type":"map_tiles","version","base_version","scans","width","height","resolution",
  //  "origin","pose","tile_size","tiles":[{"x","y","width","height","png_base64"}]}: the tiles
  // changed since `base` (can_update() must hold). Frames for the same base are shared.
  std::shared_ptr<const std::string> frame_since(std::uint64_t base);

  std::uint64_t epoch() const { return epoch_; }
  std::uint64_t version() const { return version_; }
  // Tiles in the current image (for tests and figures).
  std::size_t tile_count() const { return tiles_.size(); }

 private:
  using TileKey = std::pair<std::int64_t, std::int64_t>;  // world tile column, row
  struct Tile {
    std::uint64_t hash = 0;     // of its pixels within the image, with their rectangle
    std::uint64_t changed = 0;  // the version its content last changed
  };
  struct Rect {
    int x = 0, y = 0, width = 0, height = 0;  // image pixels, row 0 = top (highest y)
  };
  Rect rect_of(const TileKey& key) const;

  std::shared_ptr<const pipeline::MapSnapshot> snapshot_;  // the observed one
  std::string raster_;                                     // its PGM pixels, row 0 = top
  std::uint64_t epoch_ = 0;
  std::uint64_t version_ = 0;
  float resolution_ = 0.0f;
  std::int64_t cell_x0_ = 0, cell_y0_ = 0;  // world cell of the image's lower-left pixel
  float phase_x_ = 0.0f, phase_y_ = 0.0f;   // the origin's offset from the lattice, in cells
  std::map<TileKey, Tile> tiles_;
  std::map<std::uint64_t, std::shared_ptr<const std::string>> frames_;  // by base, this version
};

}  // namespace refmap::daemon::http
