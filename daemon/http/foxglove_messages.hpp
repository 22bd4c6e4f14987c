// refmap's state as Foxglove messages (docs/foxglove.md): the JSON encoding (`encoding: json`) of
// Foxglove's own schemas (foxglove.Grid, LaserScan, FrameTransform, PosesInFrame, SceneUpdate,
// PointCloud; the schema texts are daemon/http/foxglove_schemas/, from the npm package
// @foxglove/schemas). Pure: pipeline types in, message text out. Shared by the live WebSocket
// (foxglove_session.hpp) and the MCAP recordings (mcap_recorder.hpp).
//
// Frames: `map` (the SLAM world frame), `base_link` (the robot: SLAM's pose is the scanner's, so
// base_link <- laser is the identity), `laser` (the 2D scanner: x forward, y left).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pipeline/masked_scan.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "pipeline/trajectory_log.hpp"
#include "slam/occupancy_export.hpp"
#include "slam/pose2.hpp"

namespace refmap::daemon::http::foxglove {

inline constexpr std::string_view kMapFrame = "map";
inline constexpr std::string_view kBaseFrame = "base_link";
inline constexpr std::string_view kLaserFrame = "laser";

// Grid cell values (field "occupancy", INT8): those of a ROS nav_msgs/OccupancyGrid, which
// Foxglove's "map" colour mode draws: 0 free, 100 occupied, -1 unknown.
inline constexpr std::int8_t kGridFree = 0;
inline constexpr std::int8_t kGridOccupied = 100;
inline constexpr std::int8_t kGridUnknown = -1;

// foxglove.Grid in frame `map`: one INT8 cell per map cell, row 0 at the lowest y (the grid's
// pose is the world position of cell (0, 0)'s lower-left corner), cell_size = resolution.
std::string grid_message(const slam::OccupancyGrid& grid, std::int64_t time_ns);

// foxglove.LaserScan in frame `laser` of echo `echo` (0 = the sensor's first) of every beam:
// ranges in m, 0 where the beam has no such echo in range; intensities raw.
std::string laser_scan_message(const pipeline::MaskedScan& scan, int echo, std::int64_t time_ns);

// foxglove.FrameTransform map -> base_link (SLAM's pose) and base_link -> laser (identity).
std::string robot_transform_message(const slam::Pose2& pose, std::int64_t time_ns);
std::string laser_transform_message(std::int64_t time_ns);

// foxglove.PosesInFrame in frame `map`: every pose, in order.
std::string trajectory_message(std::span<const slam::Pose2> poses, std::int64_t time_ns);

// foxglove.SceneUpdate in frame `map` from the objects document (GET /api/v1/objects): every
// 2D object as a line coloured by kind (mirror red, glass cyan, other grey) with a text naming its
// kind and length; 3D objects ("objects3d") as closed outlines. Metadata: kind, confidence,
// length_m and each vote. Replaces all entities sent before (a deletion of type ALL first).
std::string scene_update_message(const nlohmann::json& objects, std::int64_t time_ns);

// foxglove.PointCloud in frame `map`: the 3D map's occupied voxel centres (x y z FLOAT32, stride
// 12), and the last sweep's filtered echoes (x y z intensity FLOAT32, label UINT8 = EchoLabel:
// 0 valid, 1 surface, 2 affected; stride 17).
std::string cloud_message(std::span<const Eigen::Vector3f> points, std::int64_t time_ns);
std::string sweep_message(std::span<const pipeline::CloudPoint3> points, std::int64_t time_ns);

// {"sec", "nsec"} of a time in ns (negative times clamp to 0: the schema's minimum).
nlohmann::json time_json(std::int64_t time_ns);

}  // namespace refmap::daemon::http::foxglove
