// CARMEN log reader (FLASER messages only), plain text or gzip:
//   FLASER n r1 .. rn x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname
//   logger_timestamp
// Ranges in m; poses world <- robot in m and rad (in a "corrected" log, x y theta are the
// reference trajectory).
#pragma once

#include <filesystem>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slam/beam_geometry.hpp"
#include "slam/pose2.hpp"

namespace refmap::eval {

struct CarmenLaserScan {
  std::vector<float> ranges;  // m
  slam::Pose2 pose;           // world <- robot (laser), the log's (corrected) estimate
  slam::Pose2 odom;
  double ipc_timestamp = 0.0;  // s
  std::string hostname;
  double logger_timestamp = 0.0;  // s
};

// One FLASER line; nullopt for another message type or a malformed line.
std::optional<CarmenLaserScan> parse_flaser(std::string_view line);

struct CarmenLog {
  std::vector<CarmenLaserScan> scans;
  int malformed = 0;  // FLASER lines that did not parse
  // The front laser's field of view (rad) from a `PARAM laser_front_laser_fov` (or
  // `laser_frontlaser_fov`) line; nullopt when the log does not say (this collection: 180 deg).
  std::optional<double> front_fov_rad;
};

CarmenLog parse_carmen(std::istream& in);
// Reads a log file; names ending in .gz are decompressed (zlib). Throws std::runtime_error when
// the file cannot be read.
CarmenLog read_carmen_file(const std::filesystem::path& path);

inline constexpr double kCarmenDefaultFov = 3.14159265358979323846;  // rad: the front SICK

// FLASER beam layout from the beam count and the field of view, centred on the laser's x axis.
// An odd count has a beam at both edges (181 beams over 180 deg: 1 deg steps; 361: 0.5 deg);
// an even count is the same lattice without its last beam (180: 1 deg from -90 deg to +89 deg;
// 360: 0.5 deg), the layout CARMEN's SICK driver writes. `fov_rad` <= 0: the default.
slam::BeamGeometry flaser_geometry(int count, double fov_rad = kCarmenDefaultFov,
                                   float max_range = 80.0f);

}  // namespace refmap::eval
