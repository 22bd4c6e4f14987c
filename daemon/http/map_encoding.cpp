#include "daemon/http/map_encoding.hpp"

#include <png.h>

#include <boost/beast/core/detail/base64.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

namespace refmap::daemon::http {

namespace {

void append_to_string(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}

// libpng reports errors by longjmp: nothing with a destructor lives in this frame.
bool write_png(std::string* out, int width, int height, const std::uint8_t* pixels, int colour_type,
               std::size_t channels) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, out, append_to_string, nullptr);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               colour_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    png_write_row(
        png, pixels + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * channels);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

std::string encode_gray_png(int width, int height, std::span<const std::uint8_t> pixels) {
  if (width <= 0 || height <= 0 ||
      pixels.size() < static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    return {};
  }
  std::string out;
  if (!write_png(&out, width, height, pixels.data(), PNG_COLOR_TYPE_GRAY, 1)) return {};
  return out;
}

std::string encode_rgb_png(int width, int height, std::span<const std::uint8_t> rgb) {
  if (width <= 0 || height <= 0 ||
      rgb.size() < static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3) {
    return {};
  }
  std::string out;
  if (!write_png(&out, width, height, rgb.data(), PNG_COLOR_TYPE_RGB, 3)) return {};
  return out;
}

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
    const auto& g = snapshot_->grid;
    const nlohmann::json frame = {
        {"type", "map"},
        {"version", snapshot_->version},
        {"scans", snapshot_->scans},
        {"width", g.width},
        {"height", g.height},
        {"resolution", static_cast<double>(g.resolution)},
        {"origin", {static_cast<double>(g.origin.x()), static_cast<double>(g.origin.y())}},
        {"pose", {{"x", snapshot_->pose.x}, {"y", snapshot_->pose.y}, {"yaw", snapshot_->pose.yaw}}},
        {"png_base64", base64(png())}};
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
