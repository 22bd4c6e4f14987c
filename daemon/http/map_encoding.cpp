#include "daemon/http/map_encoding.hpp"

#include <boost/beast/core/detail/base64.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

namespace refmap::daemon::http {

std::string to_png(const slam::OccupancyGrid& grid) {
  // The PGM's pixels, so both images agree by construction.
  const std::string pgm = slam::to_pgm(grid);
  const std::size_t n = static_cast<std::size_t>(std::max(grid.width, 0)) *
                        static_cast<std::size_t>(std::max(grid.height, 0));
  if (n == 0 || pgm.size() < n) return {};
  const auto* pixels = reinterpret_cast<const std::uint8_t*>(pgm.data() + (pgm.size() - n));
  return encode_gray_png(grid.width, grid.height, {pixels, n});
}

std::string base64(std::string_view bytes) {
  namespace b64 = boost::beast::detail::base64;
  std::string out(b64::encoded_size(bytes.size()), '\0');
  out.resize(b64::encode(out.data(), bytes.data(), bytes.size()));
  return out;
}

nlohmann::json map_frame_header(const pipeline::MapSnapshot& snapshot) {
  const auto& g = snapshot.grid;
  return {{"version", snapshot.version},
          {"scans", snapshot.scans},
          {"width", g.width},
          {"height", g.height},
          {"resolution", static_cast<double>(g.resolution)},
          {"origin", {static_cast<double>(g.origin.x()), static_cast<double>(g.origin.y())}},
          {"pose", {{"x", snapshot.pose.x}, {"y", snapshot.pose.y}, {"yaw", snapshot.pose.yaw}}}};
}

MapEncodings::MapEncodings(std::shared_ptr<const pipeline::MapSnapshot> snapshot)
    : snapshot_(std::move(snapshot)) {}

std::string MapEncodings::etag() const {
  return "\"" + std::to_string(snapshot_->version) + "\"";
}

const std::string& MapEncodings::pgm() {
  if (!pgm_) pgm_ = slam::to_pgm(snapshot_->grid);
  return *pgm_;
}

const std::string& MapEncodings::yaml() {
  if (!yaml_) yaml_ = slam::to_map_yaml(snapshot_->grid, "map.pgm");
  return *yaml_;
}

const std::string& MapEncodings::png() {
  if (!png_) png_ = to_png(snapshot_->grid);
  return *png_;
}

const std::shared_ptr<const std::string>& MapEncodings::live_frame() {
  if (!live_frame_) {
    nlohmann::json frame = map_frame_header(*snapshot_);
    frame["type"] = "map";
    frame["png_base64"] = base64(png());
    live_frame_ = std::make_shared<const std::string>(frame.dump());
  }
  return live_frame_;
}

MapEncodings* MapCache::update(std::shared_ptr<const pipeline::MapSnapshot> snapshot) {
  if (!snapshot) return nullptr;
  if (!current_ || current_->shared() != snapshot) {
    current_ = std::make_unique<MapEncodings>(std::move(snapshot));
  }
  return current_.get();
}

}  // namespace refmap::daemon::http
