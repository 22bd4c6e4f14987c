#include "slam/occupancy_export.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace refmap::slam {
namespace {

TsdGrid tiny_grid() {
  TsdGridOptions o;
  o.size_exp = 3;  // 8 x 8 cells of 0.5 m in partitions of 4 x 4
  o.tile_exp = 2;
  o.cell_size = 0.5f;
  o.origin = {0.0f, 0.0f};
  TsdGrid g(o);
  *g.mutable_cell(1, 1) = {0.5f, 1.0f};   // free
  *g.mutable_cell(2, 1) = {-0.2f, 1.0f};  // surface side of a crossing: occupied
  *g.mutable_cell(3, 1) = {-0.9f, 1.0f};  // behind the surface: unknown
  *g.mutable_cell(1, 2) = {1.0f, 2.0f};   // free
  return g;
}

TEST(OccupancyExport, ClassifiesAndCropsToTheKnownCells) {
  const OccupancyGrid m = to_occupancy(tiny_grid());
  ASSERT_EQ(m.width, 3);
  ASSERT_EQ(m.height, 2);
  EXPECT_FLOAT_EQ(m.resolution, 0.5f);
  EXPECT_FLOAT_EQ(m.origin.x(), 0.5f);
  EXPECT_FLOAT_EQ(m.origin.y(), 0.5f);
  EXPECT_EQ(m.at(0, 0), Occupancy::kFree);
  EXPECT_EQ(m.at(1, 0), Occupancy::kOccupied);
  EXPECT_EQ(m.at(2, 0), Occupancy::kUnknown);
  EXPECT_EQ(m.at(0, 1), Occupancy::kFree);
  EXPECT_EQ(m.at(1, 1), Occupancy::kUnknown);
  EXPECT_EQ(m.at(2, 1), Occupancy::kUnknown);
}

// Row 0: a wall seen from the left, its truncation band behind it, and free space that a beam
// carved past the band's back (through a pane beside the wall): at the truncation (+1, no surface
// within a cell) beside a cell deeper than the one before it. No beam met a surface there.
// Row 2: a wall's end, as steep, the cell before it as deep: a surface. Row 4: a thin object's
// back face, the positive side short of the truncation: a surface.
TEST(OccupancyExport, TheBackOfATruncationBandAgainstCarvedFreeSpaceIsNoSurface) {
  TsdGridOptions o;
  o.size_exp = 3;
  o.tile_exp = 2;
  o.cell_size = 0.5f;
  o.origin = {0.0f, 0.0f};
  TsdGrid g(o);
  const float band[] = {0.3f, -0.1f, -0.5f, -0.9f, 1.0f};
  for (int x = 0; x < 5; ++x) *g.mutable_cell(x, 0) = {band[x], 1.0f};
  const float end[] = {-0.1f, -0.1f, 1.0f};
  for (int x = 0; x < 3; ++x) *g.mutable_cell(x, 2) = {end[x], 1.0f};
  const float back_face[] = {-0.64f, -0.71f, 0.61f};
  for (int x = 0; x < 3; ++x) *g.mutable_cell(x, 4) = {back_face[x], 1.0f};
  const OccupancyGrid m = to_occupancy(g);
  ASSERT_EQ(m.width, 5);
  ASSERT_EQ(m.height, 5);
  EXPECT_EQ(m.at(0, 0), Occupancy::kFree);
  EXPECT_EQ(m.at(1, 0), Occupancy::kOccupied);  // the wall: +0.3 | -0.1
  EXPECT_EQ(m.at(2, 0), Occupancy::kUnknown);   // inside the band
  EXPECT_EQ(m.at(3, 0), Occupancy::kUnknown);   // -0.5 | -0.9 | +1.0: the band's back
  EXPECT_EQ(m.at(4, 0), Occupancy::kFree);
  EXPECT_EQ(m.at(0, 2), Occupancy::kUnknown);   // no positive neighbour
  EXPECT_EQ(m.at(1, 2), Occupancy::kOccupied);  // -0.1 | -0.1 | +1.0: the wall's end
  EXPECT_EQ(m.at(1, 4), Occupancy::kOccupied);  // -0.64 | -0.71 | +0.61: a desk's back face
}

TEST(OccupancyExport, PgmHeaderAndRowsTopDown) {
  const std::string pgm = to_pgm(to_occupancy(tiny_grid()));
  const std::string header = "P5\n3 2\n255\n";
  ASSERT_EQ(pgm.size(), header.size() + 6);
  EXPECT_EQ(pgm.substr(0, header.size()), header);
  const std::vector<unsigned char> px(pgm.begin() + static_cast<long>(header.size()), pgm.end());
  EXPECT_EQ(px, (std::vector<unsigned char>{254, 205, 205, 254, 0, 205}));
}

TEST(OccupancyExport, MapServerYaml) {
  EXPECT_EQ(to_map_yaml(to_occupancy(tiny_grid()), "map.pgm"),
            "image: map.pgm\nresolution: 0.5\norigin: [0.5, 0.5, 0.0]\nmode: trinary\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
}

// refmap's cell size 0.025 m is no float: its double is 0.02500000037252903. map.yaml says
// 0.025, and an origin of many cells far from zero likewise reads back as the same float.
TEST(OccupancyExport, MapYamlHasPlainDecimalsAndTrinaryMode) {
  OccupancyGrid m;
  m.resolution = 0.025f;
  m.origin = {-12.3f * 0.025f * 40.0f, 0.0001f};  // -12.3 m, and a value %g would print as 1e-04
  const YAML::Node y = YAML::Load(to_map_yaml(m, "map.pgm"));
  EXPECT_EQ(y["resolution"].Scalar(), "0.025");
  EXPECT_EQ(y["mode"].Scalar(), "trinary");
  ASSERT_EQ(y["origin"].size(), 3u);
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string text = y["origin"][i].Scalar();
    EXPECT_EQ(text.find_first_of("eE"), std::string::npos) << text;
    EXPECT_EQ(y["origin"][i].as<float>(), m.origin[static_cast<Eigen::Index>(i)]) << text;
  }
  EXPECT_EQ(y["origin"][1].Scalar(), "0.0001");
  EXPECT_EQ(y["resolution"].as<float>(), 0.025f);
}

TEST(OccupancyExport, EmptyGrid) {
  const OccupancyGrid m = to_occupancy(TsdGrid{});
  EXPECT_EQ(m.width, 0);
  EXPECT_EQ(to_pgm(m), "P5\n0 0\n255\n");
}

TEST(OccupancyExport, TrajectoryJson) {
  const std::vector<StampedPose> poses{{0.0, {0.0, 0.0, 0.0}}, {0.025, {1.5, -2.0, 0.25}}};
  EXPECT_EQ(trajectory_json(poses),
            "{\"poses\": [\n  {\"time\": 0, \"x\": 0, \"y\": 0, \"yaw\": 0},\n"
            "  {\"time\": 0.025, \"x\": 1.5, \"y\": -2, \"yaw\": 0.25}\n]}\n");
  EXPECT_EQ(trajectory_json({}), "{\"poses\": []}\n");
}

TEST(OccupancyExport, WriterProducesBothFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "refmap_occupancy_export_test";
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(write_map(to_occupancy(tiny_grid()), dir / "map"));
  EXPECT_EQ(std::filesystem::file_size(dir / "map.pgm"), 17U);
  EXPECT_TRUE(std::filesystem::exists(dir / "map.yaml"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace refmap::slam
