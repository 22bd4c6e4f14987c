#include "daemon/http/map_overlay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "daemon/http/map_encoding.hpp"

namespace refmap::daemon::http {

namespace {

// World (m) to pixel (column, row) of the map image; row 0 is the highest y.
struct PixelFrame {
  const slam::OccupancyGrid& grid;
  Eigen::Vector2d pixel(const Eigen::Vector2d& world) const {
    const double col = (world.x() - grid.origin.x()) / grid.resolution;
    const double up = (world.y() - grid.origin.y()) / grid.resolution;
    return {col, static_cast<double>(grid.height) - up};
  }
};

Rgb colour_of(const std::string& kind) {
  if (kind == "mirror") return kMirrorColour;
  if (kind == "glass") return kGlassColour;
  return kOtherObjectColour;
}

}  // namespace

std::optional<OverlayLayers> parse_overlays(std::string_view list, std::string& error) {
  OverlayLayers layers;
  if (list.empty()) {
    error = "overlay must name at least one of trajectory, objects, robot";
    return std::nullopt;
  }
  while (true) {
    const std::size_t comma = list.find(',');
    const std::string_view name = list.substr(0, comma);
    bool* layer = name == "trajectory" ? &layers.trajectory
                  : name == "objects"  ? &layers.objects
                  : name == "robot"    ? &layers.robot
                                       : nullptr;
    if (layer == nullptr) {
      error = "unknown overlay '" + std::string(name) +
              "': use trajectory, objects, robot (comma-separated)";
      return std::nullopt;
    }
    if (*layer) {
      error = "overlay '" + std::string(name) + "' is given twice";
      return std::nullopt;
    }
    *layer = true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return layers;
}

std::vector<OverlayObject> overlay_objects(const nlohmann::json& document) {
  std::vector<OverlayObject> out;
  const auto it = document.find("objects");
  if (it == document.end() || !it->is_array()) return out;
  for (const nlohmann::json& o : *it) {
    if (!o.contains("a") || !o.contains("b") || !o["a"].is_array() || !o["b"].is_array()) continue;
    if (o["a"].size() < 2 || o["b"].size() < 2) continue;
    out.push_back({{o["a"][0].get<double>(), o["a"][1].get<double>()},
                   {o["b"][0].get<double>(), o["b"][1].get<double>()},
                   o.value("kind", std::string("other"))});
  }
  return out;
}

std::vector<std::uint8_t> overlay_pixels(const slam::OccupancyGrid& grid,
                                         const OverlayLayers& layers,
                                         std::span<const slam::Pose2> path,
                                         std::span<const OverlayObject> objects) {
  const std::string pgm = slam::to_pgm(grid);
  const std::size_t n = static_cast<std::size_t>(std::max(grid.width, 0)) *
                        static_cast<std::size_t>(std::max(grid.height, 0));
  std::vector<std::uint8_t> rgb(n * 3);
  if (n == 0 || pgm.size() < n) return {};
  const auto* gray = reinterpret_cast<const std::uint8_t*>(pgm.data() + (pgm.size() - n));
  for (std::size_t i = 0; i < n; ++i) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = gray[i];

  const PixelFrame frame{grid};
  image::RgbCanvas canvas(grid.width, grid.height, rgb);
  if (layers.trajectory) {
    for (std::size_t i = 1; i < path.size(); ++i) {
      canvas.line(frame.pixel(path[i - 1].translation()), frame.pixel(path[i].translation()),
                  kPathColour, 1);
    }
    if (path.size() == 1)
      canvas.line(frame.pixel(path[0].translation()), frame.pixel(path[0].translation()),
                  kPathColour, 1);
  }
  if (layers.objects) {
    for (const OverlayObject& o : objects)
      canvas.line(frame.pixel(o.a), frame.pixel(o.b), colour_of(o.kind), 2);
  }
  if (layers.robot && !path.empty()) {
    const slam::Pose2& robot = path.back();
    // 0.2 m: about a small robot's footprint radius; at least 3 pixels to be seen on a coarse map.
    const double radius = std::max(0.2 / grid.resolution, 3.0);
    const Eigen::Vector2d centre = frame.pixel(robot.translation());
    canvas.disc(centre, radius, kRobotColour);
    const Eigen::Vector2d heading(std::cos(robot.yaw),
                                  -std::sin(robot.yaw));  // rows grow downwards
    canvas.line(centre, centre + heading * (2 * radius), kRobotColour, 2);
  }
  return rgb;
}

std::string overlay_png(const slam::OccupancyGrid& grid, const OverlayLayers& layers,
                        std::span<const slam::Pose2> path, std::span<const OverlayObject> objects) {
  const std::vector<std::uint8_t> rgb = overlay_pixels(grid, layers, path, objects);
  if (rgb.empty()) return {};
  return encode_rgb_png(grid.width, grid.height, rgb);
}

}  // namespace refmap::daemon::http
