// The SLAM stage's motion compensation (pipeline/scan_deskew.hpp) end to end: refmap-sim renders
// each beam from the pose the robot has when it is taken, the pipeline maps the scans.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "pipeline/pipeline2d.hpp"
#include "tests/support/scene_scans.hpp"

namespace refmap::pipeline {
namespace {

// A 16 m x 2 m corridor, nothing else. The robot drives 0.5 m east (the first scans, which
// fix the map's frame, are taken moving straight: under 7 mm of skew), then turns on the spot
// 1.5 m from the west end at 45 deg/s, to 180 deg and back (8 s). The side walls 8 to 14 m away are
// seen at grazing incidence, where a beam's bearing error moves its end point across the wall.
constexpr const char* kTurningInACorridor = R"(version: 1
seed: 20261225
noise: on
scanner:
  height: 0.30
materials:
  wall: {kind: diffuse, albedo: 0.8, exponent: 0.5}
objects:
  - {id: corridor, material: wall, z: [0, 2.6], points: [[0, 0], [16, 0], [16, 2], [0, 2], [0, 0]]}
trajectory:
  speed: 0.35
  turn_rate: 45
  waypoints:
    - [1.0, 1.0, 0]
    - [1.5, 1.0, 0]
    - [1.5, 1.0, 90]
    - [1.5, 1.0, 180]
    - [1.5, 1.0, 90]
    - [1.5, 1.0, 0]
)";

struct FarWalls {
  int occupied = 0;      // cells of the map 8 m or more east of the robot
  int off = 0;           // of those, more than two cells from the wall they belong to
  int free_outside = 0;  // free cells more than a cell beyond a wall: carved through it
};

FarWalls map_while_turning(bool deskew) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("refmap-deskew-corridor-" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << kTurningInACorridor;
  const auto scans = test_support::scene_file_scans(376, path);
  std::filesystem::remove(path);
  Pipeline2dOptions options;
  options.filters = false;  // nothing reflects here; the test is about geometry
  options.deskew = deskew;
  Pipeline2d pipe(options);
  for (std::size_t k = 0; k < scans.size(); ++k) {
    pipe.on_scan(scip::TimedScan{scans[k], static_cast<std::int64_t>(k) * 25'000'000,
                                 static_cast<std::uint64_t>(k) * 25, scans[k].timestamp_ms});
  }
  pipe.finish();
  const auto grid = pipe.occupancy();
  FarWalls far;
  if (!grid) return far;
  // The map's frame is the robot's start: world = map + (1, 1).
  for (int y = 0; y < grid->height; ++y) {
    for (int x = 0; x < grid->width; ++x) {
      const slam::Occupancy o = grid->at(x, y);
      const float wx = grid->origin.x() + (x + 0.5f) * grid->resolution + 1.0f;
      const float wy = grid->origin.y() + (y + 0.5f) * grid->resolution + 1.0f;
      if (wx < 9.5f) continue;
      const float outside = std::max({-wy, wy - 2.0f, wx - 16.0f});  // m beyond a wall
      if (o == slam::Occupancy::kFree && outside > 0.025f) ++far.free_outside;
      if (o != slam::Occupancy::kOccupied) continue;
      ++far.occupied;
      if (std::abs(outside) > 0.05f) ++far.off;
    }
  }
  return far;
}

TEST(Pipeline2dDeskew, ACorridorMappedWhileTurningOnTheSpotKeepsItsFarWallsOnTheWalls) {
  const FarWalls skewed = map_while_turning(false);
  const FarWalls deskewed = map_while_turning(true);
  std::printf("far walls: skewed %d of %d off, %d free outside; deskewed %d of %d off, %d\n",
              skewed.off, skewed.occupied, skewed.free_outside, deskewed.off, deskewed.occupied,
              deskewed.free_outside);
  ASSERT_GT(deskewed.occupied, 500) << "the far walls are mapped";
  EXPECT_EQ(deskewed.off, 0);
  // Skewed, beams that really ended on a wall seem to pass a few cm beyond the other one and
  // carve free space there (corridor-facing-mirrors' far corner had a 9 cm pocket of it).
  EXPECT_GT(skewed.free_outside, 0) << "a test that cannot fail";
  EXPECT_EQ(deskewed.free_outside, 0);
}

}  // namespace
}  // namespace refmap::pipeline
