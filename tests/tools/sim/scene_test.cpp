#include "tools/sim/scene.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tools/sim/raytracer.hpp"

namespace refmap::sim {
namespace {

const std::string kMinimal = R"(
version: 1
seed: 5
noise: off
materials:
  paper: {kind: diffuse}
  silver: {kind: mirror, echo_window_deg: 6}
objects:
  - {id: wall, material: paper, points: [[2, -2], [2, 2]]}
  - {id: m1, material: silver, points: [[1, 1], [1.5, 1.2]], z: [0.1, 0.8]}
trajectory:
  poses: [[0, 0, 0, 0], [1, 1, 0, 90]]
)";

std::string error_of(const std::string& yaml) {
  try {
    (void)parse_scene(yaml, "test.yaml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

std::string with(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

TEST(Scene, ParsesAMinimalScene) {
  const Scene s = parse_scene(kMinimal, "test.yaml");
  EXPECT_EQ(s.seed, 5U);
  EXPECT_FALSE(s.noise);
  ASSERT_EQ(s.materials.size(), 2U);
  EXPECT_EQ(s.materials[1].kind, MaterialKind::mirror);
  EXPECT_DOUBLE_EQ(s.materials[1].echo_window_deg, 6.0);
  EXPECT_DOUBLE_EQ(s.materials[1].reflectance, default_material(MaterialKind::mirror).reflectance);
  ASSERT_EQ(s.objects.size(), 2U);
  EXPECT_EQ(s.objects[1].material, 1U);
  EXPECT_DOUBLE_EQ(s.objects[1].zmax, 0.8);
  EXPECT_NEAR(s.trajectory.pose_at(1.0).yaw, deg_to_rad(90.0), 1e-12);
  // Scanner defaults: UTM-30LX-EW.
  EXPECT_EQ(s.scanner.step_count(), 1081);
  EXPECT_NEAR(s.scanner.step_angle(0), deg_to_rad(-135.0), 1e-12);
  EXPECT_NEAR(s.scanner.step_angle(1080), deg_to_rad(135.0), 1e-12);
  EXPECT_NEAR(s.scanner.step_time(1440), 0.025, 1e-15);
}

TEST(Scene, UnknownKeyIsAnErrorNamingTheKeyAndTheFile) {
  const std::string e = error_of(with("seed: 5", "seed: 5\nsede: 6"));
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("'sede'"), std::string::npos) << e;
  const std::string nested = error_of(with("echo_window_deg: 6", "echo_window: 6"));
  EXPECT_NE(nested.find("materials.silver.echo_window"), std::string::npos) << nested;
  // A key of another kind is unknown too: glass has no reflectance.
  const std::string kind = error_of(with("kind: mirror,", "kind: glass, reflectance: 0.5,"));
  EXPECT_NE(kind.find("reflectance"), std::string::npos) << kind;
}

TEST(Scene, BadValueNamesKeyValueAndRange) {
  const std::string e = error_of(with("echo_window_deg: 6", "echo_window_deg: 120"));
  EXPECT_NE(e.find("materials.silver.echo_window_deg"), std::string::npos) << e;
  EXPECT_NE(e.find("120"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 90]"), std::string::npos) << e;
  EXPECT_NE(e.find("test.yaml:"), std::string::npos) << e;
  const std::string nan = error_of(with("echo_window_deg: 6", "echo_window_deg: wide"));
  EXPECT_NE(nan.find("'wide'"), std::string::npos) << nan;
}

TEST(Scene, StructuralErrors) {
  EXPECT_NE(error_of(with("version: 1", "version: 2")).find("version"), std::string::npos);
  EXPECT_NE(error_of(with("material: paper", "material: cardboard")).find("cardboard"),
            std::string::npos);
  EXPECT_NE(error_of(with("kind: diffuse", "kind: velvet")).find("velvet"), std::string::npos);
  EXPECT_NE(error_of(with("id: m1", "id: wall")).find("duplicate"), std::string::npos);
  EXPECT_NE(error_of(with("[1, 1, 0, 90]", "[0, 1, 0, 90]")).find("increase"), std::string::npos);
  EXPECT_NE(error_of(with("[[2, -2], [2, 2]]", "[[2, -2]]")).find("points"), std::string::npos);
  EXPECT_NE(error_of(with("poses:", "speed: 1\n  poses:")).find("trajectory.speed"),
            std::string::npos);
  EXPECT_NE(error_of("version: 1\nmaterials: [").find("YAML"), std::string::npos);
}

TEST(Scene, WaypointTrajectory) {
  const Scene s =
      parse_scene(with("poses: [[0, 0, 0, 0], [1, 1, 0, 90]]",
                       "speed: 0.5\n  turn_rate: 45\n  waypoints: [[0, 0, 0], [2, 0, 0]]"),
                  "test.yaml");
  EXPECT_NEAR(s.trajectory.duration(), 4.0, 1e-12);
}

TEST(Scene, EveryBundledSceneLoadsAndDrivesLongEnough) {
  const std::filesystem::path dir = std::filesystem::path(REFMAP_SOURCE_DIR) / "config" / "scenes";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    if (entry.path().stem().string().ends_with("-3d")) continue;  // 3D: tests/tools/sim3d
    ++count;
    SCOPED_TRACE(entry.path().string());
    Scene s;
    ASSERT_NO_THROW(s = load_scene(entry.path()));
    EXPECT_TRUE(s.noise);
    EXPECT_GT(s.trajectory.duration(), 12.5);  // > 500 scans at 40 Hz
    // Every scan sees something: the scanner never looks into the void.
    const Simulator sim(s);
    RenderedScan scan;
    sim.render_scan(0.0, scan);
    int echoes = 0;
    for (const RenderedBeam& b : scan.beams) echoes += b.echo_count;
    EXPECT_GT(echoes, 500);
  }
  EXPECT_GE(count, 3);
}

TEST(Scene, LoopScenesReturnToTheirStart) {
  for (const char* name : {"office-mirror.yaml", "corridor-glass.yaml"}) {
    SCOPED_TRACE(name);
    const Scene s =
        load_scene(std::filesystem::path(REFMAP_SOURCE_DIR) / "config" / "scenes" / name);
    const Pose2 a = s.trajectory.pose_at(0.0);
    const Pose2 b = s.trajectory.pose_at(s.trajectory.duration());
    EXPECT_LT(std::hypot(a.x - b.x, a.y - b.y), 0.5);  // loop closure: thesis A.4
    EXPECT_GT(s.trajectory.duration(), 60.0);
  }
}

TEST(Scene, MissingFileIsAnError) {
  EXPECT_THROW((void)load_scene("/nonexistent/scene.yaml"), SceneError);
}

}  // namespace
}  // namespace refmap::sim
