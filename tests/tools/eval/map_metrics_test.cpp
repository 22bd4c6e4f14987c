#include "tools/eval/map_metrics.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace refmap::eval {
namespace {

// A 40 x 40 map at 5 cm, origin (0, 0): free everywhere, occupied along the row y = 1.0 m
// (cells y index 20) for x in [0, 1) m, plus one stray occupied cell far from any wall.
OccupancyMap wall_map() {
  OccupancyMap m;
  m.width = m.height = 40;
  m.resolution = 0.05;
  m.pixels.assign(1600, 254);
  auto set = [&](int x, int y) { m.pixels[static_cast<std::size_t>((39 - y) * 40 + x)] = 0; };
  for (int x = 0; x < 20; ++x) set(x, 20);
  set(35, 5);  // a phantom
  return m;
}

TEST(MapMetrics, PhantomFractionAndCoverageOnAKnownMap) {
  const OccupancyMap map = wall_map();
  // Cell centres of row 20 lie at y = 1.025; the wall is at y = 1.025 from x = 0 to 2 m, of which
  // the map covers the first metre.
  const std::vector<TruthSegment> truth{{1, {0.0, 1.025}, {2.0, 1.025}, SurfaceCategory::Wall},
                                        {2, {0.0, 0.5}, {0.5, 0.5}, SurfaceCategory::Mirror}};
  const MapScores s = score_map(map, Rigid2{}, truth);
  EXPECT_EQ(s.occupied_cells, 21u);
  EXPECT_EQ(s.phantom_cells, 1u);
  EXPECT_NEAR(s.phantom_fraction, 1.0 / 21.0, 1e-12);
  ASSERT_TRUE(s.walls);
  EXPECT_NEAR(*s.walls, 0.5, 0.03);
  ASSERT_TRUE(s.mirror);
  EXPECT_DOUBLE_EQ(*s.mirror, 0.0);
  EXPECT_FALSE(s.glass);
  EXPECT_FALSE(s.behind_glass);
}

TEST(MapMetrics, AlignmentCarriesTheMapIntoTheSceneFrame) {
  const OccupancyMap map = wall_map();
  // The same wall, but the scene frame is the map frame shifted by (+3, +1).
  const std::vector<TruthSegment> truth{{1, {3.0, 2.025}, {4.0, 2.025}, SurfaceCategory::Wall}};
  const MapScores s = score_map(map, Rigid2{0.0, {3.0, 1.0}}, truth);
  ASSERT_TRUE(s.walls);
  EXPECT_NEAR(*s.walls, 1.0, 1e-9);
  EXPECT_EQ(s.phantom_cells, 1u);
}

TEST(MapMetrics, ReadsMapServerFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "refmap_map_metrics_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream pgm(dir / "m.pgm", std::ios::binary);
    pgm << "P5\n# comment\n3 2\n255\n";
    const unsigned char px[] = {0, 254, 205, 254, 254, 0};
    pgm.write(reinterpret_cast<const char*>(px), 6);
    std::ofstream yaml(dir / "m.yaml");
    yaml << "image: m.pgm\nresolution: 0.1\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  }
  const OccupancyMap m = read_occupancy_map((dir / "m.yaml").string());
  EXPECT_EQ(m.width, 3);
  EXPECT_EQ(m.height, 2);
  EXPECT_TRUE(m.occupied(0, 1));   // top-left pixel is row y = 1 from the bottom
  EXPECT_TRUE(m.occupied(2, 0));
  EXPECT_FALSE(m.occupied(2, 1));  // unknown (205) is not occupied
  EXPECT_NEAR(m.cell_centre(0, 0).x(), -0.95, 1e-12);
  EXPECT_NEAR(m.cell_centre(0, 0).y(), 2.05, 1e-12);
  std::filesystem::remove_all(dir);
}

TEST(MapMetrics, ReportsABrokenMapWithItsFile) {
  EXPECT_THROW(read_occupancy_map("/nonexistent/map.yaml"), std::runtime_error);
}

}  // namespace
}  // namespace refmap::eval
