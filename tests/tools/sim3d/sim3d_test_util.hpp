// Tiny synthetic 3D worlds for the 3D simulator tests.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "tests/tools/sim/sim_test_util.hpp"
#include "tools/sim/world3d/scene3d.hpp"

namespace refmap::sim3d::testing {

// A scene of config/scenes (REFMAP_SOURCE_DIR: the test targets' source tree).
inline Scene3d bundled(const std::string& name) {
  return load_scene3d(std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes" / name);
}

// Noise off, the standard scanner, one material of each kind, the robot standing at the origin
// facing +x, the rig axis `height` above the floor.
inline Scene3d tiny_scene3d(double height = 1.0,
                            std::vector<sim::TimedPose> poses = {{0.0, {0.0, 0.0, 0.0}}}) {
  Scene3d s;
  s.source = "tiny3d";
  s.noise = false;
  s.seed = 11;
  s.rig.mount = {0.0, 0.0, height};
  s.scanner.height_m = height;
  s.materials = sim::testing::one_material_of_each_kind();
  s.trajectory = Trajectory(std::move(poses));
  return s;
}

using sim::testing::material_index;

inline void add_polygon(Scene3d& s, const std::string& id, const std::string& material,
                        std::vector<Vec3> corners) {
  Object3 o;
  o.id = id;
  o.material = material_index(s, material);
  o.faces.push_back(std::move(corners));
  s.objects.push_back(std::move(o));
}

// An axis-aligned rectangle in the plane x = const (y, z ranges).
inline std::vector<Vec3> rect_x(double x, double y0, double y1, double z0, double z1) {
  return {{x, y0, z0}, {x, y1, z0}, {x, y1, z1}, {x, y0, z1}};
}
inline std::vector<Vec3> rect_y(double y, double x0, double x1, double z0, double z1) {
  return {{x0, y, z0}, {x0, y, z1}, {x1, y, z1}, {x1, y, z0}};
}
inline std::vector<Vec3> rect_z(double z, double x0, double x1, double y0, double y1) {
  return {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
}

}  // namespace refmap::sim3d::testing
