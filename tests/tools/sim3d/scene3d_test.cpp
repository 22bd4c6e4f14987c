// The 3D scene format: what a valid file gives, and errors that name file, line, key and value.
#include "tools/sim/world3d/scene3d.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

namespace refmap::sim3d {
namespace {

const std::string kValid = R"(version: 1
dimensions: 3
seed: 5
noise: off
scanner:
  range_noise: 0.02
rig:
  mount: [0.1, 0, 0.6]
  rpm: 12
  start_angle_deg: 90
  optical_offset: [0, 0.01, 0.02]
  tilt_deg: 1.5
materials:
  wall: {kind: diffuse, albedo: 0.7}
  mirror: {kind: mirror, echo_window_deg: 6}
objects:
  - id: room
    material: wall
    box: {min: [0, 0, 0], max: [4, 3, 2.5]}
  - id: mirror
    material: mirror
    corners: [[3.9, 1, 0], [3.9, 1.6, 0], [3.95, 1.6, 0.4], [3.95, 1, 0.4]]
  - id: steps
    material: wall
    faces:
      - [[0, 0, 0], [1, 0, 0], [1, 1, 0]]
      - [[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]
trajectory:
  poses:
    - [0, 1, 1, 0]
    - [2, 2, 1, 90]
)";

std::string with(const std::string& from, const std::string& to) {
  std::string s = kValid;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

std::string error_of(const std::string& text) {
  try {
    parse_scene3d(text, "bad.yaml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(Scene3d, ValidSceneLoadsWithRigMaterialsAndFaces) {
  const Scene3d s = parse_scene3d(kValid, "ok.yaml");
  EXPECT_EQ(s.seed, 5u);
  EXPECT_FALSE(s.noise);
  EXPECT_DOUBLE_EQ(s.scanner.range_noise_m, 0.02);
  EXPECT_DOUBLE_EQ(s.rig.mount.z, 0.6);
  EXPECT_DOUBLE_EQ(s.scanner.height_m, 0.6);
  EXPECT_DOUBLE_EQ(s.rig.rpm, 12.0);
  EXPECT_NEAR(s.rig.start_angle, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(s.rig.tilt, 1.5 * std::numbers::pi / 180, 1e-12);
  EXPECT_DOUBLE_EQ(s.rig.optical_offset.z, 0.02);
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_DOUBLE_EQ(s.materials[1].echo_window_deg, 6.0);
  EXPECT_DOUBLE_EQ(s.materials[1].reflectance,
                   sim::default_material(MaterialKind::mirror).reflectance);
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects[0].faces.size(), 6u);  // a box without `faces` has all six
  EXPECT_EQ(s.objects[1].faces.size(), 1u);
  EXPECT_EQ(s.objects[2].faces.size(), 2u);
  EXPECT_EQ(s.objects[2].faces[0].size(), 3u);
  EXPECT_DOUBLE_EQ(s.trajectory.duration(), 2.0);
}

TEST(Scene3d, BoxFacesLieOnTheBoxSides) {
  const Vec3 lo{0, 0, 0}, hi{4, 3, 2.5};
  for (Vec3 c : box_face(lo, hi, "ceiling")) EXPECT_DOUBLE_EQ(c.z, 2.5);
  for (Vec3 c : box_face(lo, hi, "x_max")) EXPECT_DOUBLE_EQ(c.x, 4.0);
  for (Vec3 c : box_face(lo, hi, "y_min")) EXPECT_DOUBLE_EQ(c.y, 0.0);
  const Scene3d s =
      parse_scene3d(with("box: {min: [0, 0, 0], max: [4, 3, 2.5]}",
                         "box: {min: [0, 0, 0], max: [4, 3, 2.5], faces: [floor, x_min]}"),
                    "ok.yaml");
  EXPECT_EQ(s.objects[0].faces.size(), 2u);
}

TEST(Scene3d, ErrorsNameFileLineKeyAndValue) {
  EXPECT_EQ(error_of(with("  mount: [0.1, 0, 0.6]\n", "  mount: [0.1, 0, 0.6]\n  axis: x\n")),
            "bad.yaml:9: key 'rig.axis': unknown key (allowed here: mount, rpm, start_angle_deg, "
            "optical_offset, tilt_deg)");
  EXPECT_EQ(error_of(with("rpm: 12", "rpm: 500")),
            "bad.yaml:9: key 'rig.rpm': value 500 out of range [-120, 120]");
  EXPECT_EQ(error_of(with("dimensions: 3", "dimensions: 2")),
            "bad.yaml:2: key 'dimensions': value '2' unsupported (allowed: 3)");
  EXPECT_NE(error_of(with("dimensions: 3\n", "")).find("key 'dimensions': missing"),
            std::string::npos);
  EXPECT_EQ(error_of(with("range_noise: 0.02", "height: 0.3")),
            "bad.yaml:6: key 'scanner.height': not used in 3D: the height is rig.mount's z (the "
            "rotation axis)");
  EXPECT_EQ(error_of(with("[3.95, 1, 0.4]]", "[3.95, 1, 0.45]]")),
            "bad.yaml:22: key 'objects[1].corners': value '[3.95, 1, 0.45]' is off the polygon's "
            "plane by more than 1 mm");
  EXPECT_EQ(error_of(with("[1, 1, 0]]", "[1, 0.5, 0], [1, 1, 0], [0.9, 0.5, 0]]")),
            "bad.yaml:26: key 'objects[2].faces[0]': value '[0.9, 0.5, 0]' makes the polygon "
            "non-convex (split it into convex parts)");
  EXPECT_EQ(error_of(with("max: [4, 3, 2.5]}", "max: [4, 0, 2.5]}")),
            "bad.yaml:19: key 'objects[0].box.max': value '[4, 0, 2.5]' must exceed min on every "
            "axis");
  EXPECT_EQ(error_of(with("max: [4, 3, 2.5]}", "max: [4, 3, 2.5], faces: [roof]}")),
            "bad.yaml:19: key 'objects[0].box.faces': value 'roof' is not one of floor, ceiling, "
            "x_min, x_max, y_min, y_max");
  EXPECT_EQ(error_of(with("id: steps", "id: room")),
            "bad.yaml:23: key 'objects[2].id': duplicate id 'room'");
  EXPECT_EQ(error_of(with("material: mirror\n", "material: silver\n")),
            "bad.yaml:21: key 'objects[1].material': value 'silver' is not a material defined "
            "under 'materials'");
  EXPECT_EQ(error_of(with("echo_window_deg: 6", "echo_window_deg: 120")),
            "bad.yaml:15: key 'materials.mirror.echo_window_deg': value 120 out of range [0, 90]");
  EXPECT_EQ(error_of(with("[3.9, 1, 0], [3.9, 1.6, 0]", "[3.9, 1, 0], [3.9, 1, 0]")),
            "bad.yaml:22: key 'objects[1].corners': value '[3.9, 1, 0]' repeats the previous "
            "corner");
  EXPECT_NE(error_of(with("    corners: [[3.9",
                          "    box: {min: [0, 0, 0], max: [1, 1, 1]}\n    corners: [[3.9"))
                .find("key 'objects[1]': give exactly one of 'corners', 'faces' or 'box'"),
            std::string::npos);
  EXPECT_NE(error_of("version: 1\ndimensions: 3\nobjects: [\n").find("bad.yaml:"),
            std::string::npos);
}

}  // namespace
}  // namespace refmap::sim3d

namespace refmap::sim3d {
namespace {

TEST(Scene3d, ThreeDScenesAreToldFromTwoDOnes) {
  const std::filesystem::path scenes = std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes";
  EXPECT_TRUE(is_scene3d_file(scenes / "room-mirror-3d.yaml"));
  EXPECT_TRUE(is_scene3d_file(scenes / "stairway-glass-3d.yaml"));
  EXPECT_FALSE(is_scene3d_file(scenes / "office-mirror.yaml"));
  EXPECT_FALSE(is_scene3d_file(scenes / "no-such-scene.yaml"));
}

}  // namespace
}  // namespace refmap::sim3d
