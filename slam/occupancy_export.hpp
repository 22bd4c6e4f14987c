// Export of the TSD map as an occupancy grid in the ROS map_server format (PGM P5 + YAML), and
// of a trajectory as JSON. Pure functions produce the bytes and text; write_* do the file I/O.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "slam/pose2.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

enum class Occupancy : std::uint8_t { kUnknown, kFree, kOccupied };

struct OccupancyGrid {
  int width = 0;
  int height = 0;
  float resolution = 0.0f;             // m per cell
  Eigen::Vector2f origin{0.0f, 0.0f};  // world position of the lower-left corner of cell (0, 0)
  std::vector<Occupancy> cells;        // row-major, row 0 at the lowest y
  Occupancy at(int x, int y) const { return cells[static_cast<std::size_t>(y * width + x)]; }
};

// Free: known with tsd > 0. Occupied: known with tsd <= 0 next to a known positive cell
// (4-neighbourhood), i.e. the surface side of a zero crossing. Everything else (never seen,
// or inside/behind a surface) is unknown. Cropped to the known cells' bounding box.
OccupancyGrid to_occupancy(const TsdGrid& grid);

// PGM P5, 8 bit, first row = highest y: 254 free, 0 occupied, 205 unknown.
std::string to_pgm(const OccupancyGrid& map);
// map_server YAML: image, resolution, origin [x, y, yaw] (plain decimals, shortest that read back
// as the grid's floats), mode trinary, negate 0, thresholds 0.65 / 0.196.
std::string to_map_yaml(const OccupancyGrid& map, std::string_view image_file);

struct StampedPose {
  double time = 0.0;  // s
  Pose2 pose;         // world <- sensor
};
// {"poses": [{"time": t, "x": x, "y": y, "yaw": yaw}, ...]}, m and rad.
std::string trajectory_json(std::span<const StampedPose> poses);

// Writes <stem>.pgm and <stem>.yaml; false when a file cannot be written.
bool write_map(const OccupancyGrid& map, const std::filesystem::path& stem);
bool write_text(const std::filesystem::path& path, std::string_view text);

}  // namespace refmap::slam
