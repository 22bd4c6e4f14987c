// 3D scene format (docs/simulator-3d.md): the 2D format's materials, scanner and trajectory, with
// planar polygons for objects and the rotating rig that spins the scanner. Loaded once,
// validated, then read-only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/sim/scene.hpp"
#include "tools/sim/trajectory.hpp"
#include "tools/sim/world3d/geometry3.hpp"

namespace refmap::sim3d {

using sim::Material;
using sim::MaterialKind;
using sim::ScannerConfig;
using sim::SceneError;
using sim::Trajectory;

// One object: a planar convex polygon (`corners`), a list of them (`faces`), or the faces of an
// axis-aligned box (`box`).
struct Object3 {
  std::string id;
  std::size_t material = 0;              // index into Scene3d::materials
  std::vector<std::vector<Vec3>> faces;  // each a planar convex polygon, corners in order
};

// The rig that spins the scanner (docs/simulator-3d.md, "Rig geometry"). The rotation axis is
// horizontal along the robot's +x and lies in the scan plane ("rolling scan", thesis fig. 3.16b);
// at rig angle 0 the scanner is upright and scans the horizontal plane like the 2D scanner.
struct RigConfig {
  Vec3 mount{0.0, 0.0, 0.5};  // a point of the axis in the robot frame (m); z = height over floor
  double rpm = 10.0;          // used when no motor drives the rig (thesis A.2: 10 rpm)
  double start_angle = 0.0;   // rad, rig angle at scene time 0
  // Extrinsics: the optical centre's offset from the axis point, in the rotating frame (m), and
  // the scan plane's tilt: the scanner pitched about its own y axis (rad, positive raises the
  // AFRT beam at rig angle 0), so the axis no longer lies exactly in the scan plane.
  Vec3 optical_offset{0.0, 0.0, 0.0};
  double tilt = 0.0;
};

struct Scene3d {
  std::string source;  // file name (for messages and the truth file)
  std::uint64_t seed = 0;
  bool noise = true;
  ScannerConfig scanner;  // height_m is unused: the rig's mount gives the height
  RigConfig rig;
  std::vector<Material> materials;
  std::vector<Object3> objects;
  Trajectory trajectory;  // the robot's (x, y, yaw) over time
};

// Errors name the file, the line, the key and the value (SceneError, as in 2D).
Scene3d load_scene3d(const std::filesystem::path& file);
Scene3d parse_scene3d(const std::string& yaml_text, const std::string& source_name);

// True if the file is a YAML map whose `dimensions` is 3 (how refmap-sim tells a 3D scene from a
// 2D one before loading it). False for 2D scenes and for files that do not parse.
bool is_scene3d_file(const std::filesystem::path& file);

// The faces of a box by name: floor, ceiling, x_min, x_max, y_min, y_max.
std::vector<Vec3> box_face(Vec3 lo, Vec3 hi, const std::string& face);

}  // namespace refmap::sim3d
