// tools/eval/map3d_score on a tiny constructed scene whose answers are known by construction.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/tools/sim3d/sim3d_test_util.hpp"
#include "tools/eval/map3d_score.hpp"

namespace refmap::eval3d {
namespace {

using sim3d::testing::add_polygon;
using sim3d::testing::rect_x;

// A wall x = 6 (y, z in [-2, 2] x [0, 2.5]), a 60 x 40 cm mirror on x = 4 about (4, -1, 0.5),
// and a 1 x 1 m pane on x = 4 about (4, 1, 1) with the wall behind it.
sim3d::Scene3d scene() {
  sim3d::Scene3d s = sim3d::testing::tiny_scene3d(0.5);
  add_polygon(s, "wall", "paper", rect_x(6.0, -2.0, 2.0, 0.0, 2.5));
  add_polygon(s, "mirror-a", "mirror", rect_x(4.0, -1.3, -0.7, 0.3, 0.7));
  add_polygon(s, "pane", "glass", rect_x(4.0, 0.5, 1.5, 0.5, 1.5));
  return s;
}

FoundObject3d found(const std::string& kind, double x, double y0, double y1, double z0, double z1) {
  FoundObject3d f;
  f.kind = kind;
  f.corners = {Eigen::Vector3d(x, y0, z0), Eigen::Vector3d(x, y1, z0), Eigen::Vector3d(x, y1, z1),
               Eigen::Vector3d(x, y0, z1)};
  f.width_m = y1 - y0;
  f.height_m = z1 - z0;
  return f;
}

TEST(Map3dScore, PhantomsObjectsAndCoverage) {
  const double res = 0.025;
  std::vector<Eigen::Vector3f> occupied;
  occupied.emplace_back(5.99f, 0.0f, 1.0f);   // on the wall
  occupied.emplace_back(5.0f, -1.0f, 0.5f);   // in free space: a phantom
  occupied.emplace_back(4.0f, -1.0f, 0.5f);   // on the mirror
  const std::vector<FoundObject3d> objects{found("mirror", 4.01, -1.29, -0.71, 0.31, 0.72),
                                           found("glass", 4.0, 0.5, 1.5, 0.5, 1.5),
                                           found("mirror", 2.0, 0.0, 0.5, 0.0, 0.5)};  // matches nothing
  const std::vector<Eigen::Vector3d> origins{{0.0, 0.0, 0.5}};
  const Map3dScore s = score_map3d(scene(), occupied, res, objects, origins);
  EXPECT_EQ(s.occupied_voxels, 3u);
  EXPECT_EQ(s.phantom_voxels, 1u);
  EXPECT_NEAR(s.phantom_fraction, 1.0 / 3.0, 1e-12);
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].id, "mirror-a");
  EXPECT_EQ(s.objects[0].found_kind, "mirror");
  EXPECT_EQ(s.objects[0].found_index, 0);
  EXPECT_NEAR(s.objects[0].width_m, 0.6, 1e-9);
  EXPECT_NEAR(s.objects[0].height_m, 0.4, 1e-9);
  EXPECT_NEAR(s.objects[0].width_error_m, -0.02, 1e-9);
  EXPECT_NEAR(s.objects[0].height_error_m, 0.01, 1e-9);
  EXPECT_NEAR(s.objects[0].max_corner_error_m, std::sqrt(0.01 * 0.01 + 0.01 * 0.01 + 0.02 * 0.02), 1e-9);
  EXPECT_EQ(s.objects[1].found_kind, "glass");
  EXPECT_EQ(s.false_objects, 1);
  // One voxel covers the mirror's samples within 2 voxels (5 cm) of its centre only.
  EXPECT_GT(s.mirror_coverage, 0.0);
  EXPECT_LT(s.mirror_coverage, 0.1);
  // The wall behind the pane is seen through it from the origin; one voxel keeps a few samples.
  EXPECT_GT(s.behind_glass_samples, 100u);
  EXPECT_LT(s.behind_glass_kept, 0.05);
  EXPECT_EQ(to_json(s)["phantom_voxels"], 1);
}

TEST(Map3dScore, AFullyMappedSurfaceBehindGlassIsKept) {
  const double res = 0.025;
  std::vector<Eigen::Vector3f> occupied;
  for (double y = -2.0; y <= 2.0; y += res)
    for (double z = 0.0; z <= 2.5; z += res) occupied.emplace_back(6.0f, static_cast<float>(y), static_cast<float>(z));
  const std::vector<Eigen::Vector3d> origins{{0.0, 0.0, 0.5}};
  const Map3dScore s = score_map3d(scene(), occupied, res, {}, origins);
  EXPECT_EQ(s.phantom_voxels, 0u);
  EXPECT_DOUBLE_EQ(s.behind_glass_kept, 1.0);
  EXPECT_EQ(s.objects[0].found_kind, "none");
  EXPECT_EQ(s.false_objects, 0);
}

TEST(Map3dScore, SweepOriginsFollowTheTrajectory) {
  sim3d::Scene3d s = sim3d::testing::tiny_scene3d(0.5, {{0.0, {1.0, 2.0, 0.0}}, {6.0, {1.0, 2.0, 0.0}}});
  s.rig.rpm = 10.0;  // a half turn: 3 s
  const auto origins = sweep_origins(s);
  ASSERT_EQ(origins.size(), 2u);  // at 1.5 s and 4.5 s
  EXPECT_NEAR(origins[0].x(), 1.0, 1e-9);
  EXPECT_NEAR(origins[0].y(), 2.0, 1e-9);
  EXPECT_NEAR(origins[0].z(), 0.5, 1e-9);
}

}  // namespace
}  // namespace refmap::eval3d
