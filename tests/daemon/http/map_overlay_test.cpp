// map.png?overlay=...: the drawing (pure) on a known grid, and the endpoint over loopback.
#include "daemon/http/map_overlay.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "daemon/http/api_server.hpp"
#include "http_test_support.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;

// 40 x 20 free cells of 0.1 m, lower-left corner at (-1, -0.5): x in [-1, 3), y in [-0.5, 1.5).
slam::OccupancyGrid free_grid() {
  slam::OccupancyGrid g;
  g.width = 40;
  g.height = 20;
  g.resolution = 0.1f;
  g.origin = {-1.0f, -0.5f};
  g.cells.assign(800, slam::Occupancy::kFree);
  return g;
}

// The pixel of the cell holding world point (x, y): column from the left, row from the top.
Rgb pixel_at(const std::vector<std::uint8_t>& rgb, const slam::OccupancyGrid& g, double x,
             double y) {
  const int col = static_cast<int>(std::floor((x - g.origin.x()) / g.resolution));
  const int row = g.height - 1 - static_cast<int>(std::floor((y - g.origin.y()) / g.resolution));
  const std::size_t i = (static_cast<std::size_t>(row) * static_cast<std::size_t>(g.width) +
                         static_cast<std::size_t>(col)) *
                        3;
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

constexpr Rgb kFreeGray{254, 254, 254};

TEST(MapOverlay, LayersAreParsedAndUnknownOnesNamed) {
  std::string error;
  const auto all = parse_overlays("trajectory,objects,robot", error);
  ASSERT_TRUE(all);
  EXPECT_TRUE(all->trajectory && all->objects && all->robot);
  const auto robot = parse_overlays("robot", error);
  ASSERT_TRUE(robot);
  EXPECT_TRUE(robot->robot && !robot->trajectory && !robot->objects);
  EXPECT_FALSE(parse_overlays("robot,grid", error));
  EXPECT_NE(error.find("'grid'"), std::string::npos) << error;
  EXPECT_FALSE(parse_overlays("robot,robot", error));
  EXPECT_FALSE(parse_overlays("", error));
  EXPECT_FALSE(parse_overlays("robot,", error));
}

TEST(MapOverlay, PathObjectsAndRobotAreDrawnWhereTheyAre) {
  const slam::OccupancyGrid g = free_grid();
  // Along y = 0.05 (a row of cell centres) from x = -0.95 to 0.95, then up to y = 0.95.
  const std::vector<slam::Pose2> path = {
      {-0.95, 0.05, 0.0}, {0.95, 0.05, 0.0}, {0.95, 0.95, M_PI / 2}};
  const std::vector<OverlayObject> objects = {{{2.05, -0.45}, {2.05, 1.45}, "mirror"},
                                              {{-0.95, 1.35}, {0.55, 1.35}, "glass"}};
  const auto plain = overlay_pixels(g, {}, path, objects);
  EXPECT_EQ(pixel_at(plain, g, 0.05, 0.05), kFreeGray) << "no layer: the map's gray";

  const auto drawn = overlay_pixels(g, {true, true, false}, path, objects);
  for (double x = -0.95; x < 0.95; x += 0.1)
    EXPECT_EQ(pixel_at(drawn, g, x, 0.05), kPathColour) << x;
  for (double y = 0.05; y < 0.95; y += 0.1)
    EXPECT_EQ(pixel_at(drawn, g, 0.95, y), kPathColour) << y;
  for (double y = -0.45; y < 1.45; y += 0.1)
    EXPECT_EQ(pixel_at(drawn, g, 2.05, y), kMirrorColour) << y;
  for (double x = -0.95; x < 0.55; x += 0.1)
    EXPECT_EQ(pixel_at(drawn, g, x, 1.35), kGlassColour) << x;
  // Away from everything drawn: untouched.
  EXPECT_EQ(pixel_at(drawn, g, 0.05, 0.55), kFreeGray);
  EXPECT_EQ(pixel_at(drawn, g, 2.85, 0.55), kFreeGray);
  EXPECT_EQ(pixel_at(drawn, g, 1.45, -0.35), kFreeGray);

  // The robot: the last pose, a disc of 0.2 m, heading +y (towards the top of the image).
  const auto robot = overlay_pixels(g, {false, false, true}, path, objects);
  EXPECT_EQ(pixel_at(robot, g, 0.95, 0.95), kRobotColour);
  EXPECT_EQ(pixel_at(robot, g, 1.05, 0.95), kRobotColour);
  EXPECT_EQ(pixel_at(robot, g, 0.95, 1.35), kRobotColour) << "the heading line, beyond the disc";
  EXPECT_EQ(pixel_at(robot, g, 0.95, 0.55), kFreeGray) << "not behind the robot";
  EXPECT_EQ(pixel_at(robot, g, -0.95, 0.05), kFreeGray) << "no path without its layer";
}

TEST(MapOverlay, ObjectsComeFromTheObjectsDocument) {
  const nlohmann::json doc = {{"objects",
                               {{{"kind", "glass"}, {"a", {1.0, 2.0}}, {"b", {3.0, 4.0}}},
                                {{"kind", "mirror"}, {"a", {0.0, 0.0}}, {"b", {0.5, 0.0}}},
                                {{"id", 3}}}}};  // no end points: not drawable, left out
  const auto objects = overlay_objects(doc);
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].kind, "glass");
  EXPECT_EQ(objects[0].b, Eigen::Vector2d(3.0, 4.0));
  EXPECT_EQ(objects[1].kind, "mirror");
}

std::optional<Image> decode_rgb_png(const std::string& bytes) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size())) return std::nullopt;
  image.format = PNG_FORMAT_RGB;
  Image img{static_cast<int>(image.width), static_cast<int>(image.height), {}};
  img.pixels.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, img.pixels.data(), 0, nullptr)) return std::nullopt;
  return img;
}

TEST(MapOverlay, EndpointDrawsTheRobotAndRefusesUnknownOverlays) {
  TestBackend backend;
  LiveFeed feed;
  pipeline::TrajectoryLog trajectory;
  ClientLoop loop;
  HttpOptions options;
  options.port = 0;
  ApiServer server(options, backend, &feed, &trajectory);
  ASSERT_EQ(server.start(), "");
  const slam::OccupancyGrid g = free_grid();
  backend.publish(snapshot_of(g, 3));
  pipeline::TrajectoryEntry e;
  e.pose = {0.45, 0.45, 0.0};
  trajectory.append(e);

  const Response res = get(loop, server.port(), "/api/v1/map.png?overlay=trajectory,objects,robot");
  ASSERT_EQ(res.result_int(), 200) << res.body();
  EXPECT_EQ(res[bhttp::field::content_type], "image/png");
  const auto image = decode_rgb_png(res.body());
  ASSERT_TRUE(image);
  ASSERT_EQ(image->width, g.width);
  ASSERT_EQ(image->height, g.height);
  EXPECT_EQ(pixel_at(image->pixels, g, 0.45, 0.45), kRobotColour);
  EXPECT_EQ(pixel_at(image->pixels, g, 2.85, 1.35), kFreeGray);
  // The same drawing as the pure function makes.
  const std::vector<slam::Pose2> path = {e.pose};
  EXPECT_EQ(image->pixels, overlay_pixels(g, {true, true, true}, path, {}));
  // Without overlay: the gray map as before.
  const auto gray = decode_png(get(loop, server.port(), "/api/v1/map.png").body());
  ASSERT_TRUE(gray);
  EXPECT_EQ(gray->pixels.size(), static_cast<std::size_t>(g.width * g.height));

  for (const char* bad : {"/api/v1/map.png?overlay=heatmap",
                          "/api/v1/map.png?overlay=", "/api/v1/map.png?overlay=robot,robot"}) {
    const Response r = get(loop, server.port(), bad);
    EXPECT_EQ(r.result_int(), 400) << bad;
    const auto j = nlohmann::json::parse(r.body());
    EXPECT_EQ(j["error"], "bad_query");
    EXPECT_FALSE(j["reason"].get<std::string>().empty());
  }
  auto head = make_request(bhttp::verb::head, "/api/v1/map.png?overlay=robot");
  const Response h = fetch(loop, server.port(), head);
  EXPECT_EQ(h.result_int(), 200);
  EXPECT_EQ(h[bhttp::field::content_length], std::to_string(res.body().size()));
}

}  // namespace
}  // namespace refmap::daemon::http
