// GET /api/v1/map.png?overlay=trajectory,objects,robot (issue 17): the map as an RGB PNG with the
// robot's path, the mirrors and glass the Post-Filter found, and the robot drawn over it
// (docs/api.md). Pure: map, poses and objects in, PNG bytes out.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/image/rgb_canvas.hpp"
#include "slam/occupancy_export.hpp"
#include "slam/pose2.hpp"

namespace refmap::daemon::http {

struct OverlayLayers {
  bool trajectory = false;
  bool objects = false;
  bool robot = false;
};

// "trajectory,objects,robot" (any of them, any order, each at most once). nullopt and `error`
// set for an unknown or repeated name or an empty list.
std::optional<OverlayLayers> parse_overlays(std::string_view list, std::string& error);

struct OverlayObject {
  Eigen::Vector2d a, b;  // end points, map frame (m)
  std::string kind;      // mirror | glass | other
};

// The 2D objects of an objects document (GET /api/v1/objects: "objects" with "a", "b", "kind").
std::vector<OverlayObject> overlay_objects(const nlohmann::json& objects_document);

// Colours (RGB): the path blue, mirrors red, glass cyan, other objects orange, the robot green.
using image::Rgb;  // daemon/image/rgb_canvas.hpp
inline constexpr Rgb kPathColour{0, 90, 255};
inline constexpr Rgb kMirrorColour{230, 0, 0};
inline constexpr Rgb kGlassColour{0, 200, 230};
inline constexpr Rgb kOtherObjectColour{255, 140, 0};
inline constexpr Rgb kRobotColour{0, 170, 0};

// The RGB pixels (row-major, first row = highest y, as the PGM) of the map's gray values with the
// chosen layers drawn over them: the path as a 1-pixel polyline through the poses, each object as
// a 2-pixel-wide line between its end points, the robot (the last pose) as a disc of 0.2 m
// radius (at least 3 pixels) with a line of twice that length along its heading.
std::vector<std::uint8_t> overlay_pixels(const slam::OccupancyGrid& grid,
                                         const OverlayLayers& layers,
                                         std::span<const slam::Pose2> path,
                                         std::span<const OverlayObject> objects);

// overlay_pixels as an 8-bit RGB PNG; empty for an empty map.
std::string overlay_png(const slam::OccupancyGrid& grid, const OverlayLayers& layers,
                        std::span<const slam::Pose2> path, std::span<const OverlayObject> objects);

}  // namespace refmap::daemon::http
