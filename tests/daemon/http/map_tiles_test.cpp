// The WebSocket's map tiles (docs/api.md, "map=tiles"): only changed tiles go out, and a client
// that composes them as documented holds exactly the server's map image.
#include "daemon/http/map_tiles.hpp"

#include <gtest/gtest.h>

#include <boost/beast/core/detail/base64.hpp>
#include <set>

#include "daemon/http/api_server.hpp"
#include "http_test_support.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;
using O = slam::Occupancy;

// A `width` x `height` grid at 5 cm whose lower-left cell is world cell (x0, y0); every cell's
// state follows from its world cell, so two grids over the same place agree where they overlap.
slam::OccupancyGrid lattice_grid(int x0, int y0, int width, int height) {
  slam::OccupancyGrid g;
  g.width = width;
  g.height = height;
  g.resolution = 0.05f;
  g.origin = {static_cast<float>(x0) * 0.05f, static_cast<float>(y0) * 0.05f};
  g.cells.resize(static_cast<std::size_t>(width * height));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int wx = x0 + x, wy = y0 + y;
      const int k = ((wx * 7 + wy * 13) % 11 + 11) % 11;
      g.cells[static_cast<std::size_t>(y * width + x)] = k < 6   ? O::kFree
                                                         : k < 8 ? O::kOccupied
                                                                 : O::kUnknown;
    }
  }
  return g;
}

// The client side of docs/api.md: a whole map replaces the image; map_tiles first moves the held
// image to the frame's extent (by the origins' difference), then pastes each tile.
struct ComposedMap {
  Image image;
  double origin_x = 0, origin_y = 0, resolution = 0;
  std::uint64_t version = 0;

  void apply(const nlohmann::json& f) {
    const int w = f["width"], h = f["height"];
    const double ox = f["origin"][0], oy = f["origin"][1], res = f["resolution"];
    if (f["type"] == "map") {
      image = *decode_png(decode_base64(f["png_base64"]));
    } else {
      ASSERT_EQ(f["base_version"].get<std::uint64_t>(), version);
      Image next{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w * h), 205)};
      const int dx = static_cast<int>(std::lround((origin_x - ox) / res));
      const int dy =
          static_cast<int>(std::lround(((oy + h * res) - (origin_y + image.height * res)) / res));
      for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
          if (x + dx >= 0 && x + dx < w && y + dy >= 0 && y + dy < h)
            next.pixels[static_cast<std::size_t>((y + dy) * w + x + dx)] =
                image.pixels[static_cast<std::size_t>(y * image.width + x)];
      for (const auto& t : f["tiles"]) {
        const Image tile = *decode_png(decode_base64(t["png_base64"]));
        ASSERT_EQ(tile.width, t["width"].get<int>());
        ASSERT_EQ(tile.height, t["height"].get<int>());
        const int tx = t["x"], ty = t["y"];
        for (int y = 0; y < tile.height; ++y)
          for (int x = 0; x < tile.width; ++x)
            next.pixels[static_cast<std::size_t>((ty + y) * w + tx + x)] =
                tile.pixels[static_cast<std::size_t>(y * tile.width + x)];
      }
      image = std::move(next);
    }
    origin_x = ox;
    origin_y = oy;
    resolution = res;
    version = f["version"];
  }

  static std::string decode_base64(const std::string& text) {
    namespace b64 = boost::beast::detail::base64;
    std::string out(b64::decoded_size(text.size()), '\0');
    out.resize(b64::decode(out.data(), text.data(), text.size()).first);
    return out;
  }
};

std::vector<std::uint8_t> pixels_of(const slam::OccupancyGrid& g) {
  return decode_pgm(slam::to_pgm(g))->pixels;
}

nlohmann::json frame_since(MapTileTracker& tiles, MapEncodings& map, std::uint64_t base) {
  tiles.observe(map);
  return nlohmann::json::parse(*tiles.frame_since(base));
}

TEST(MapTileTracker, AnUnchangedMapSendsNoTileAndOneChangedCellSendsItsTileOnly) {
  MapTileTracker tiles;
  MapEncodings v1(snapshot_of(lattice_grid(-60, 30, 200, 130), 1));
  tiles.observe(v1);
  // World cells -60..139 x 30..159: tile columns -1..2, rows 0..2 -> 12 tiles.
  EXPECT_EQ(tiles.tile_count(), 12u);

  MapEncodings same(snapshot_of(lattice_grid(-60, 30, 200, 130), 2));
  EXPECT_TRUE(frame_since(tiles, same, 1)["tiles"].empty());

  slam::OccupancyGrid changed = lattice_grid(-60, 30, 200, 130);
  for (const std::size_t i :
       {std::size_t{70 * 200 + 100}, std::size_t{70 * 200 + 101}}) {  // world (40..41, 100)
    changed.cells[i] = changed.cells[i] == O::kOccupied ? O::kFree : O::kOccupied;
  }
  MapEncodings v3(snapshot_of(changed, 3));
  const nlohmann::json f = frame_since(tiles, v3, 2);
  ASSERT_EQ(f["tiles"].size(), 1u);
  // World tile (0, 1): cells 0..63 x 64..127, image columns 60..123, rows 130-98=32..95.
  EXPECT_EQ(f["tiles"][0]["x"], 60);
  EXPECT_EQ(f["tiles"][0]["y"], 32);
  EXPECT_EQ(f["tiles"][0]["width"], 64);
  EXPECT_EQ(f["tiles"][0]["height"], 64);
  // From version 1 on, the same: tile (0, 1) is the only one dated after 1.
  EXPECT_EQ(nlohmann::json::parse(*tiles.frame_since(1))["tiles"].size(), 1u);
}

TEST(MapTileTracker, GrowthSendsOnlyTheNewAreaAndComposesToTheWholeImage) {
  MapTileTracker tiles;
  ComposedMap client;
  MapEncodings v1(snapshot_of(lattice_grid(-60, 30, 200, 130), 1));
  tiles.observe(v1);
  client.apply(nlohmann::json::parse(*v1.live_frame()));

  // West by 10 cells and north by 40: origin moves, tiles inside the old extent stay.
  const slam::OccupancyGrid grown = lattice_grid(-70, 30, 210, 170);
  MapEncodings v2(snapshot_of(grown, 2));
  const nlohmann::json f = frame_since(tiles, v2, 1);
  // Now world x -70..139, y 30..199: tile columns -2..2, rows 0..3, 20 tiles. Unchanged are
  // only the 6 tiles of columns 0..2, rows 0..1 (wholly inside the old extent); the rest are new
  // or their part in the image grew.
  EXPECT_EQ(f["tiles"].size(), 14u);
  for (const auto& t : f["tiles"]) {
    // Column 0 starts at image x 0 - (-70) = 70; row 1 ends at world y 127, image row 72.
    const bool inner = t["x"].get<int>() >= 70 && t["y"].get<int>() >= 72;
    EXPECT_FALSE(inner) << t["x"] << "," << t["y"];
  }
  client.apply(f);
  EXPECT_EQ(client.image.width, 210);
  EXPECT_EQ(client.image.height, 170);
  EXPECT_EQ(client.image.pixels, pixels_of(grown));
}

TEST(MapTileTracker, AnotherResolutionOrARestartedCountIsANewEpoch) {
  MapTileTracker tiles;
  MapEncodings v5(snapshot_of(lattice_grid(0, 0, 100, 100), 5));
  tiles.observe(v5);
  const std::uint64_t epoch = tiles.epoch();
  EXPECT_TRUE(tiles.can_update(epoch, 5));

  MapEncodings restarted(snapshot_of(lattice_grid(0, 0, 100, 100), 1));  // counts from 1 again
  tiles.observe(restarted);
  EXPECT_FALSE(tiles.can_update(epoch, 5));
  EXPECT_TRUE(tiles.can_update(tiles.epoch(), 1));

  slam::OccupancyGrid finer = lattice_grid(0, 0, 100, 100);
  finer.resolution = 0.025f;
  MapEncodings v2(snapshot_of(finer, 2));
  const std::uint64_t before = tiles.epoch();
  tiles.observe(v2);
  EXPECT_NE(tiles.epoch(), before);
}

class LiveTilesTest : public ServerTest<> {
 protected:
  void SetUp() override {
    HttpOptions options;
    options.live_map_rate_hz = 100.0;
    start(options);
  }
};

TEST_F(LiveTilesTest, ATilesClientFollowsTheMapAsGetMapPgmServesIt) {
  backend_.publish(snapshot_of(lattice_grid(-60, 30, 200, 130), 1));
  LiveClient client(loop_, port_, 0, "/api/v1/live?map=tiles");
  ComposedMap composed;
  const auto first = client.next_of("map");
  ASSERT_TRUE(first);
  composed.apply(*first);

  // The map grows west and south, then one cell changes per version.
  slam::OccupancyGrid g = lattice_grid(-80, 20, 240, 150);
  for (std::uint64_t v = 2; v <= 4; ++v) {
    auto& cell = g.cells[static_cast<std::size_t>(10 * 240 + v * 3)];
    cell = cell == O::kOccupied ? O::kFree : O::kOccupied;
    backend_.publish(snapshot_of(g, v));
    while (composed.version < v) {  // versions may coalesce; each frame builds on the last
      const auto f = client.next();
      ASSERT_TRUE(f);
      if ((*f)["type"] != "map_tiles" && (*f)["type"] != "map") continue;
      EXPECT_EQ((*f)["type"], "map_tiles");
      composed.apply(*f);
    }
  }
  const Response pgm = get(loop_, port_, "/api/v1/map.pgm");
  EXPECT_EQ(composed.image.pixels, decode_pgm(pgm.body())->pixels);
  client.close();
}

TEST_F(LiveTilesTest, StatusFramesCarryGetStatusAndABadQueryIs400) {
  LiveClient client(loop_, port_, 0, "/api/v1/live?status=1");
  const auto status = client.next_of("status");
  ASSERT_TRUE(status);
  nlohmann::json expected = nlohmann::json::parse(get(loop_, port_, "/api/v1/status").body());
  expected["type"] = "status";
  EXPECT_EQ(*status, expected);
  client.close();

  const std::string upgrade =
      "GET /api/v1/live?map=bogus HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: Upgrade\r\n"
      "Upgrade: websocket\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: "
      "dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n";
  const std::string answer = raw_exchange(loop_, port_, upgrade);
  EXPECT_EQ(answer.rfind("HTTP/1.1 400", 0), 0u) << answer;
  EXPECT_NE(answer.find("map must be full or tiles"), std::string::npos) << answer;
  const std::string unknown = raw_exchange(
      loop_, port_,
      "GET /api/v1/live?maps=tiles HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: Upgrade\r\n"
      "Upgrade: websocket\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: "
      "dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n");
  EXPECT_NE(unknown.find("unknown parameter maps"), std::string::npos) << unknown;
}

}  // namespace
}  // namespace refmap::daemon::http
