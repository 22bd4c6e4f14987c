// The map as the server sends it: PGM, map_server YAML, PNG and the WebSocket "map" frame, all
// from ONE snapshot, each encoded once on first use and then served to every client.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "daemon/image/png.hpp"
#include "pipeline/pipeline2d.hpp"
#include "slam/occupancy_export.hpp"

namespace refmap::daemon::http {

using image::encode_gray_png;  // daemon/image/png.hpp
using image::encode_rgb_png;
// The same gray values as slam::to_pgm: 254 free, 0 occupied, 205 unknown, first row = highest y.
std::string to_png(const slam::OccupancyGrid& grid);
std::string base64(std::string_view bytes);
// The keys every WebSocket map frame carries: version, scans, width, height, resolution,
// origin [x, y], pose {x, y, yaw}.
nlohmann::json map_frame_header(const pipeline::MapSnapshot& snapshot);

class MapEncodings {
 public:
  explicit MapEncodings(std::shared_ptr<const pipeline::MapSnapshot> snapshot);

  const pipeline::MapSnapshot& snapshot() const { return *snapshot_; }
  const std::shared_ptr<const pipeline::MapSnapshot>& shared() const { return snapshot_; }
  bool empty() const { return snapshot_->grid.width <= 0 || snapshot_->grid.height <= 0; }
  std::string etag() const;  // "\"<version>\""

  const std::string& pgm();
  const std::string& yaml();  // image: map.pgm
  const std::string& png();
  // {"type":"map","version","scans","width","height","resolution","origin":[x,y],"png_base64"}
  const std::shared_ptr<const std::string>& live_frame();

 private:
  std::shared_ptr<const pipeline::MapSnapshot> snapshot_;
  std::optional<std::string> pgm_, yaml_, png_;
  std::shared_ptr<const std::string> live_frame_;
};

// Holds the encodings of the newest snapshot seen; a new snapshot object replaces them (by
// identity, not version: a restarted pipeline counts versions from 1 again). Server thread only.
class MapCache {
 public:
  // nullptr when `snapshot` is.
  MapEncodings* update(std::shared_ptr<const pipeline::MapSnapshot> snapshot);

 private:
  std::unique_ptr<MapEncodings> current_;
};

}  // namespace refmap::daemon::http
