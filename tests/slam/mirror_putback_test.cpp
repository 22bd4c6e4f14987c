// A mirror's true points are put back along the reflected beams; light does not pass a wall the
// map already holds. A behind point whose put-back would end behind a mapped wall (a beam that
// passed beside the mirror's end within its footprint, or one that met a reflector no one knows)
// is not written, and the wall keeps its surface.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "slam/map_update.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {
namespace {

constexpr float kStep = 0.25f * 3.14159265f / 180.0f;  // rad: the UTM-30LX's beam step

// A wall along y = 1.5 for 0 <= x <= 6, mapped from poses on y = 0.5 facing it (yaw 0: the
// sensor frame is the world frame shifted to the pose).
void map_the_wall(TsdGrid& grid) {
  for (float x = 0.5f; x <= 5.5f; x += 0.25f) {
    std::vector<Eigen::Vector2f> points;
    for (float wx = 0.0f; wx <= 6.0f; wx += 0.01f) points.push_back({wx - x, 1.0f});
    for (int repeat = 0; repeat < 3; ++repeat) grid.push(points, {x, 0.5, 0.0}, kStep);
  }
}

// The sign of the field across the wall on x = 4.25, where the bad put-back's beam meets it.
std::optional<float> field(const TsdGrid& grid, float y) { return grid.interpolate({4.25f, y}); }

TEST(MirrorPutBack, ATruePointBehindAMappedWallIsNotWrittenAndTheWallStays) {
  TsdGrid grid;
  map_the_wall(grid);
  ASSERT_GT(field(grid, 1.4f).value_or(-1.0f), 0.0f);  // free in front of the wall
  ASSERT_LT(field(grid, 1.6f).value_or(1.0f), 0.0f);   // behind its surface
  // A mirror on x = 6 for 0 <= y <= 1, seen from (4.5, 0.2). Both beams meet it at (6, 0.8)
  // heading (1.5, 0.6); reflected they head (-1.5, 0.6). One point is put back 1.29 m beyond the
  // mirror, at (4.8, 1.28) in front of the wall; the other 3.23 m beyond, at (3.0, 2.0): behind
  // the wall, which its beam would cross at (4.25, 1.5).
  const Eigen::Vector2f sensor(4.5f, 0.2f);
  const Eigen::Vector2f to_mirror = Eigen::Vector2f(6.0f, 0.8f) - sensor;
  const Eigen::Vector2f d = to_mirror.normalized();
  const float before = to_mirror.norm();
  ObjectObservation seen;
  seen.world_from_sensor = {sensor.x(), sensor.y(), 0.0};
  seen.beam_increment = kStep;
  seen.behind = {(before + 0.8f * before) * d, (before + 2.0f * before) * d};
  const ReflectiveObject mirror{{6.0f, 0.0f}, {6.0f, 1.0f}, ObjectKind::kMirror};
  const MapUpdateReport report =
      apply_object_update(grid, mirror, std::span<const ObjectObservation>(&seen, 1));
  ASSERT_TRUE(report.error.empty()) << report.error;
  EXPECT_EQ(report.points_hidden, 1);
  EXPECT_EQ(report.points_integrated, 1);
  EXPECT_EQ(report.points_rejected, 0);
  // The wall is still there where the hidden point's beam would have carved through it.
  EXPECT_GT(field(grid, 1.4f).value_or(-1.0f), 0.0f);
  EXPECT_LT(field(grid, 1.6f).value_or(1.0f), 0.0f);
}

}  // namespace
}  // namespace refmap::slam
