// refmap-eval's 3D mode against a constructed run with known scores: real files (a truth file,
// a map3d.bt written by the 3D map, an objects.json) in a temporary directory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "slam/map3d/occupancy_map3d.hpp"
#include "tools/eval/scene3d_eval.hpp"

namespace refmap::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kVoxel = 0.025, kQuarter = kVoxel / 4;

// Voxels a span [a, b] touches on the 2.5 cm grid.
std::size_t span(double a, double b) {
  return static_cast<std::size_t>(std::floor(b / kVoxel) - std::floor(a / kVoxel)) + 1;
}

// An axis-aligned rectangle in the plane x = const, a quarter voxel inside the given bounds
// (so its voxels are span(y0 + q, y1 + q) x span(z0 + q, z1 + q)).
slam3d::PlanarQuad quad_at_x(double x, double y0, double y1, double z0, double z1) {
  const double q = kQuarter;
  return {{Eigen::Vector3d(x, y0 + q, z0 + q), Eigen::Vector3d(x, y1 + q, z0 + q), Eigen::Vector3d(x, y1 + q, z1 + q),
           Eigen::Vector3d(x, y0 + q, z1 + q)}};
}

json corners(std::initializer_list<std::array<double, 3>> cs) {
  json out = json::array();
  for (const auto& c : cs) out.push_back({c[0], c[1], c[2]});
  return out;
}

class Scene3dEval : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("refmap_scene3d_eval_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "run");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A 4 x 4 x 2.5 m room and a 60 x 40 cm mirror standing 10 cm in front of its east wall; the
  // robot stands at (2, 2) for 6 s (two half turns at 10 rpm).
  fs::path write_truth() const {
    const json room_faces = json::array({corners({{4, 0, 0}, {4, 4, 0}, {4, 4, 2.5}, {4, 0, 2.5}}),
                                         corners({{0, 0, 0}, {0, 4, 0}, {0, 4, 2.5}, {0, 0, 2.5}}),
                                         corners({{0, 0, 0}, {4, 0, 0}, {4, 0, 2.5}, {0, 0, 2.5}}),
                                         corners({{0, 4, 0}, {4, 4, 0}, {4, 4, 2.5}, {0, 4, 2.5}}),
                                         corners({{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}}),
                                         corners({{0, 0, 2.5}, {4, 0, 2.5}, {4, 4, 2.5}, {0, 4, 2.5}})});
    const json head = {
        {"format", "refmap-sim3d-truth"},
        {"version", 1},
        {"scene", "constructed"},
        {"seed", 1},
        {"noise", false},
        {"rig", {{"mount", {0, 0, 0.5}}, {"rpm", 10}, {"start_angle", 0}, {"optical_offset", {0, 0, 0}}, {"tilt", 0}}},
        {"objects",
         {{{"index", 0}, {"id", "room"}, {"material", "wall"}, {"kind", "diffuse"}, {"faces", room_faces}},
          {{"index", 1},
           {"id", "mirror-1"},
           {"material", "mirror"},
           {"kind", "mirror"},
           {"faces", {corners({{3.9, 1.7, 0.5}, {3.9, 2.3, 0.5}, {3.9, 2.3, 0.9}, {3.9, 1.7, 0.9}})}}}}}};
    const fs::path file = dir_ / "truth3d.jsonl";
    std::ofstream out(file);
    out << head.dump() << '\n'
        << json{{"scan", 0}, {"t", 0.0}, {"pose", {2.0, 2.0, 0.0}}}.dump() << '\n'
        << json{{"scan", 1}, {"t", 6.0}, {"pose", {2.0, 2.0, 0.0}}}.dump() << '\n';
    return file;
  }

  fs::path dir_;
};

TEST_F(Scene3dEval, TellsA3dTruthFileFromOthers) {
  EXPECT_TRUE(is_truth3d_file(write_truth()));
  std::ofstream(dir_ / "truth2d.jsonl") << R"({"format":"refmap-sim-truth","version":1})" << '\n';
  EXPECT_FALSE(is_truth3d_file(dir_ / "truth2d.jsonl"));
  std::ofstream(dir_ / "garbage") << "not json\n";
  EXPECT_FALSE(is_truth3d_file(dir_ / "garbage"));
  EXPECT_FALSE(is_truth3d_file(dir_ / "absent"));
}

TEST_F(Scene3dEval, ReadsTheSceneTheTruthFileRecords) {
  const sim3d::Scene3d scene = read_truth3d(write_truth());
  ASSERT_EQ(scene.objects.size(), 2u);
  EXPECT_EQ(scene.objects[0].faces.size(), 6u);
  EXPECT_EQ(scene.materials[scene.objects[1].material].kind, sim3d::MaterialKind::mirror);
  EXPECT_DOUBLE_EQ(scene.rig.mount.z, 0.5);
  EXPECT_DOUBLE_EQ(scene.trajectory.duration(), 6.0);
  EXPECT_EQ(eval3d::sweep_origins(scene).size(), 2u);  // the middles of two 3 s half turns
}

TEST_F(Scene3dEval, ScoresPhantomsObjectsAndCoverageOfAConstructedRun) {
  const sim3d::Scene3d scene = read_truth3d(write_truth());
  slam3d::OccupancyMap3d map;
  // On the east wall (voxel centres 1.25 cm from it), on the mirror, and a phantom 1 m behind it.
  const std::size_t wall = map.insert_surface(quad_at_x(3.9875, 0.5, 1.0, 1.5, 2.0));
  const std::size_t mirror = map.insert_surface(quad_at_x(3.9125, 1.7, 2.3, 0.5, 0.9));
  const std::size_t phantom = map.insert_surface(quad_at_x(4.9125, 1.8, 2.2, 0.6, 0.8));
  ASSERT_EQ(wall, span(0.5 + kQuarter, 1.0 + kQuarter) * span(1.5 + kQuarter, 2.0 + kQuarter));
  ASSERT_EQ(mirror, span(1.7 + kQuarter, 2.3 + kQuarter) * span(0.5 + kQuarter, 0.9 + kQuarter));
  ASSERT_EQ(phantom, span(1.8 + kQuarter, 2.2 + kQuarter) * span(0.6 + kQuarter, 0.8 + kQuarter));
  std::ofstream(dir_ / "run" / "map3d.bt", std::ios::binary) << map.to_bt();

  const json objects = {
      {"version", 3},
      {"objects", json::array()},
      {"objects3d",
       {// The mirror, found 2 cm short on each side (sizes from the corners).
        {{"id", 1}, {"kind", "mirror"}, {"corners", corners({{3.9, 1.71, 0.51}, {3.9, 2.29, 0.51}, {3.9, 2.29, 0.89}, {3.9, 1.71, 0.89}})}},
        // A pane on the south wall where there is none.
        {{"id", 2}, {"kind", "glass"}, {"corners", corners({{1, 0.01, 1}, {2, 0.01, 1}, {2, 0.01, 2}, {1, 0.01, 2}})}},
        // Not an object: three corners.
        {{"id", 3}, {"kind", "mirror"}, {"corners", corners({{1, 1, 1}, {2, 1, 1}, {2, 1, 2}})}}}}};
  std::ofstream(dir_ / "run" / "objects.json") << objects.dump();

  const json r = evaluate_run3d(scene, dir_ / "run");
  EXPECT_EQ(r["occupied_voxels"].get<std::size_t>(), wall + mirror + phantom);
  EXPECT_NEAR(r["phantom_fraction"].get<double>(),
              static_cast<double>(phantom) / static_cast<double>(wall + mirror + phantom), 1e-12);
  ASSERT_EQ(r["objects"].size(), 1u);
  const json& m = r["objects"][0];
  EXPECT_EQ(m["truth_id"], "mirror-1");
  EXPECT_EQ(m["kind"], "mirror");
  EXPECT_EQ(m["found_kind"], "mirror");
  EXPECT_NEAR(m["width_err_m"].get<double>(), -0.02, 1e-9);
  EXPECT_NEAR(m["height_err_m"].get<double>(), -0.02, 1e-9);
  EXPECT_EQ(r["false_objects"].get<int>(), 1);
  EXPECT_EQ(r["found_objects"].get<std::size_t>(), 2u);
  EXPECT_EQ(r["skipped_objects"].get<std::size_t>(), 1u);
  EXPECT_NEAR(r["mirror_coverage"].get<double>(), 1.0, 1e-12);  // every 5 cm sample has a voxel near
  EXPECT_EQ(r["behind_glass_samples"].get<std::size_t>(), 0u);  // no glass in the scene
  EXPECT_DOUBLE_EQ(r["map_resolution_m"].get<double>(), kVoxel);
}

TEST_F(Scene3dEval, MissingMapIsAnErrorAndNoObjectsFileMeansNoObjects) {
  const sim3d::Scene3d scene = read_truth3d(write_truth());
  EXPECT_THROW(evaluate_run3d(scene, dir_ / "run"), std::runtime_error);
  std::ofstream(dir_ / "run" / "map3d.bt") << "garbage";
  EXPECT_THROW(evaluate_run3d(scene, dir_ / "run"), std::runtime_error);
  std::ofstream(dir_ / "run" / "map3d.bt", std::ios::binary | std::ios::trunc) << slam3d::OccupancyMap3d().to_bt();
  const json r = evaluate_run3d(scene, dir_ / "run");
  EXPECT_EQ(r["occupied_voxels"].get<std::size_t>(), 0u);
  EXPECT_EQ(r["objects"][0]["found_kind"], "none");
  EXPECT_TRUE(r["objects"][0]["width_err_m"].is_null());
  EXPECT_EQ(r["false_objects"].get<int>(), 0);
}

TEST(Objects3dFromJson, TakesThe3dEntriesOfAMixedObjectsList) {
  const json j = {{"objects",
                   {{{"id", 1}, {"kind", "mirror"}, {"a", {0, 0}}, {"b", {1, 0}}},  // 2D: not ours, not an error
                    {{"id", 2},
                     {"kind", "glass"},
                     {"corners", corners({{0, 0, 0}, {0.88, 0, 0}, {0.88, 0, 1.98}, {0, 0, 1.98}})},
                     {"width_m", 0.9},
                     {"height_m", 2.0}},
                    {{"id", 3}, {"kind", "mirror"}, {"corners", "not a list"}}}}};
  std::size_t skipped = 0;
  const auto found = objects3d_from_json(j, &skipped);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].kind, "glass");
  EXPECT_DOUBLE_EQ(found[0].width_m, 0.9);  // as reported, not from the corners
  EXPECT_DOUBLE_EQ(found[0].height_m, 2.0);
  EXPECT_EQ(skipped, 1u);
  EXPECT_TRUE(objects3d_from_json(json::array()).empty());
  EXPECT_TRUE(objects3d_from_json(json("text")).empty());
}

}  // namespace
}  // namespace refmap::eval

namespace refmap::eval {
namespace {

TEST(Scene3dEvalFrame, TheRunsMapFrameIsPlacedByItsFirstPoseMatchedByStamp) {
  // refmapd's map frame is the robot's pose at its first 2D scan. Truth: the scan stamped 25 ms
  // had the robot at (3, 2.5) facing 0.5 rad; the run put that scan at (1, 0) facing 0.2 rad.
  // So scene_from_map turns by 0.3 rad and takes the run's (1, 0) to the scene's (3, 2.5).
  const fs::path dir = fs::temp_directory_path() / ("refmap_scene3d_frame_" + std::to_string(::getpid()));
  fs::create_directories(dir / "run");
  std::ofstream(dir / "truth.jsonl") << R"({"format":"refmap-sim3d-truth","version":1,"objects":[]})" << '\n'
                                     << R"({"scan":0,"t":0.0,"stamp_ms":0,"pose":[2.0,2.0,0.0]})" << '\n'
                                     << R"({"scan":1,"t":0.025,"stamp_ms":25,"pose":[3.0,2.5,0.5]})" << '\n';
  EXPECT_FALSE(scene_from_run_frame(dir / "truth.jsonl", dir / "run").has_value());  // no trajectory
  std::ofstream(dir / "run" / "trajectory.json")
      << R"({"frame":"map","poses":[{"sensor_time_ms":25,"x":1.0,"y":0.0,"yaw":0.2}]})";
  const auto f = scene_from_run_frame(dir / "truth.jsonl", dir / "run");
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->yaw, 0.3, 1e-12);
  EXPECT_NEAR(f->x + std::cos(f->yaw) * 1.0, 3.0, 1e-12);
  EXPECT_NEAR(f->y + std::sin(f->yaw) * 1.0, 2.5, 1e-12);
  std::ofstream(dir / "run" / "trajectory.json")
      << R"({"frame":"map","poses":[{"sensor_time_ms":50,"x":1.0,"y":0.0,"yaw":0.2}]})";
  EXPECT_THROW(scene_from_run_frame(dir / "truth.jsonl", dir / "run"), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace refmap::eval
