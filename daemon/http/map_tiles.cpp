#include "daemon/http/map_tiles.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "daemon/http/api_json.hpp"

namespace refmap::daemon::http {

namespace {

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  return a / b - ((a % b != 0) && ((a < 0) != (b < 0)));
}

// FNV-1a, 64 bit: a changed tile is found by its pixels' hash, so only the hashes are kept.
class Fnv1a {
 public:
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 0x100000001b3ull;
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

// A lattice phase that moved by more than this (in cells) is another lattice.
constexpr float kPhaseTolerance = 0.01f;

}  // namespace

MapTileTracker::Rect MapTileTracker::rect_of(const TileKey& key) const {
  const int w = snapshot_->grid.width, h = snapshot_->grid.height;
  const std::int64_t t = kTilePixels;
  const std::int64_t col0 = key.first * t - cell_x0_;
  const std::int64_t low_row = key.second * t - cell_y0_;  // from the bottom
  const std::int64_t x0 = std::max<std::int64_t>(col0, 0), x1 = std::min<std::int64_t>(col0 + t, w);
  const std::int64_t b0 = std::max<std::int64_t>(low_row, 0),
                     b1 = std::min<std::int64_t>(low_row + t, h);
  if (x1 <= x0 || b1 <= b0) return {};
  return {static_cast<int>(x0), static_cast<int>(h - b1), static_cast<int>(x1 - x0),
          static_cast<int>(b1 - b0)};
}

void MapTileTracker::observe(MapEncodings& map) {
  if (map.shared() == snapshot_ || map.empty()) return;
  const slam::OccupancyGrid& g = map.snapshot().grid;
  const float gx = g.origin.x() / g.resolution, gy = g.origin.y() / g.resolution;
  const std::int64_t cx = std::llround(gx), cy = std::llround(gy);
  const float px = gx - static_cast<float>(cx), py = gy - static_cast<float>(cy);
  const bool same_lattice =
      snapshot_ && g.resolution == resolution_ && std::abs(px - phase_x_) <= kPhaseTolerance &&
      std::abs(py - phase_y_) <= kPhaseTolerance && map.snapshot().version > version_;
  if (!same_lattice) {
    ++epoch_;
    tiles_.clear();
  }
  const std::string& pgm = map.pgm();
  const std::size_t n = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
  snapshot_ = map.shared();
  raster_.assign(pgm, pgm.size() - n, n);
  version_ = snapshot_->version;
  resolution_ = g.resolution;
  phase_x_ = px;
  phase_y_ = py;
  cell_x0_ = cx;
  cell_y0_ = cy;
  frames_.clear();

  std::map<TileKey, Tile> next;
  const std::int64_t t = kTilePixels;
  for (std::int64_t ty = floor_div(cy, t); ty <= floor_div(cy + g.height - 1, t); ++ty) {
    for (std::int64_t tx = floor_div(cx, t); tx <= floor_div(cx + g.width - 1, t); ++tx) {
      const TileKey key{tx, ty};
      const Rect r = rect_of(key);
      // The part of the tile inside the image, in the tile's own frame: the same part of the
      // world hashes the same wherever the image's origin is.
      const std::int64_t part[4] = {r.x - (tx * t - cx),
                                    (g.height - r.y - r.height) - (ty * t - cy), r.width, r.height};
      Fnv1a hash;
      hash.add(part, sizeof part);
      for (int row = r.y; row < r.y + r.height; ++row) {
        hash.add(raster_.data() +
                     static_cast<std::size_t>(row) * static_cast<std::size_t>(g.width) + r.x,
                 static_cast<std::size_t>(r.width));
      }
      const auto old = tiles_.find(key);
      const bool same = old != tiles_.end() && old->second.hash == hash.value();
      next.emplace(key, Tile{hash.value(), same ? old->second.changed : version_});
    }
  }
  tiles_ = std::move(next);
}

bool MapTileTracker::can_update(std::uint64_t epoch, std::uint64_t base) const {
  return snapshot_ && epoch == epoch_ && base <= version_;
}

std::shared_ptr<const std::string> MapTileTracker::frame_since(std::uint64_t base) {
  if (const auto it = frames_.find(base); it != frames_.end()) return it->second;
  const int width = snapshot_->grid.width;
  nlohmann::json tiles = nlohmann::json::array();
  std::string crop;
  for (const auto& [key, tile] : tiles_) {
    if (tile.changed <= base) continue;
    const Rect r = rect_of(key);
    crop.clear();
    for (int row = r.y; row < r.y + r.height; ++row) {
      crop.append(raster_, static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + r.x,
                  static_cast<std::size_t>(r.width));
    }
    const auto* pixels = reinterpret_cast<const std::uint8_t*>(crop.data());
    tiles.push_back(
        {{"x", r.x},
         {"y", r.y},
         {"width", r.width},
         {"height", r.height},
         {"png_base64", base64(encode_gray_png(r.width, r.height, {pixels, crop.size()}))}});
  }
  nlohmann::json frame = map_frame_header(*snapshot_);
  frame["type"] = "map_tiles";
  frame["base_version"] = base;
  frame["tile_size"] = kTilePixels;
  frame["tiles"] = std::move(tiles);
  auto out = std::make_shared<const std::string>(dump(frame));
  frames_.emplace(base, out);
  return out;
}

}  // namespace refmap::daemon::http
