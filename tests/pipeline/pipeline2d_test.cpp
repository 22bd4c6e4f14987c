#include "pipeline/pipeline2d.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <filesystem>
#include <vector>

#include "slam/occupancy_export.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"
#include "tests/support/scene_scans.hpp"

namespace refmap::pipeline {
namespace {

using refmap::test_support::office_scans;

struct RunResult {
  PipelineStats stats;
  std::vector<TrajectoryEntry> trajectory;
  std::string pgm;
};

RunResult run(const std::vector<scip::Scan>& scans, const Pipeline2dOptions& options) {
  Pipeline2d pipe(options);
  for (std::size_t k = 0; k < scans.size(); ++k) {
    pipe.on_scan(scip::TimedScan{scans[k], static_cast<std::int64_t>(k) * 25'000'000,
                                 static_cast<std::uint64_t>(k) * 25, scans[k].timestamp_ms});
  }
  pipe.finish();
  RunResult r{pipe.stats(), pipe.trajectory(), {}};
  if (const auto grid = pipe.occupancy()) r.pgm = slam::to_pgm(*grid);
  return r;
}

TEST(Pipeline2d, ReplayIsLosslessAndGivesTheSameMapTwice) {
  const auto scans = office_scans(240);
  Pipeline2dOptions options;
  options.overload = OverloadPolicy::Backpressure;
  options.queue_capacity = 2;  // far smaller than the burst: the driver side must wait
  const RunResult a = run(scans, options);
  const RunResult b = run(scans, options);
  EXPECT_EQ(a.stats.scans_in, 240u);
  EXPECT_EQ(a.stats.slam.processed, 240u);
  EXPECT_EQ(a.stats.dropped_total(), 0u);
  ASSERT_EQ(a.trajectory.size(), 240u);
  ASSERT_EQ(b.trajectory.size(), 240u);
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    EXPECT_EQ(a.trajectory[i].sequence, i);
    EXPECT_EQ(a.trajectory[i].pose.x, b.trajectory[i].pose.x);
    EXPECT_EQ(a.trajectory[i].pose.y, b.trajectory[i].pose.y);
    EXPECT_EQ(a.trajectory[i].pose.yaw, b.trajectory[i].pose.yaw);
  }
  EXPECT_FALSE(a.pgm.empty());
  EXPECT_EQ(a.pgm, b.pgm);
}

TEST(Pipeline2d, LiveOverloadDropsTheOldestAndCountsEveryScan) {
  const auto scans = office_scans(240);
  Pipeline2dOptions options;
  options.overload = OverloadPolicy::DropOldest;
  options.queue_capacity = 4;
  options.live_backlog = 1;
  // The scans arrive at once (far faster than 40 Hz): the stages must fall behind and drop.
  const RunResult r = run(scans, options);
  EXPECT_EQ(r.stats.scans_in, 240u);
  EXPECT_GT(r.stats.dropped_total(), 0u);
  // Nothing is lost silently: every scan is either processed or counted as dropped.
  EXPECT_EQ(r.stats.slam.processed + r.stats.dropped_total(), 240u);
  EXPECT_EQ(r.trajectory.size(), r.stats.slam.processed);
  // What was processed kept its order.
  for (std::size_t i = 1; i < r.trajectory.size(); ++i) {
    EXPECT_GT(r.trajectory[i].sequence, r.trajectory[i - 1].sequence);
  }
}

TEST(Pipeline2d, MapEditsReachTheSlamStageBetweenScans) {
  const auto scans = office_scans(80);
  Pipeline2dOptions options;
  Pipeline2d pipe(options);
  auto feed = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to; ++k) {
      pipe.on_scan(scip::TimedScan{scans[k], static_cast<std::int64_t>(k) * 25'000'000,
                                   static_cast<std::uint64_t>(k) * 25, scans[k].timestamp_ms});
    }
  };
  feed(0, 40);
  // Wait until the SLAM stage has mapped them, so the edits come after every scan.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (pipe.stats().slam.processed < 40 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(pipe.stats().slam.processed, 40u);
  // Clear a 20 x 20 m square around the start: the whole room seen so far becomes unknown...
  MapEdit clear;
  clear.kind = MapEdit::Kind::ClearRegion;
  clear.polygon = {Eigen::Vector2f(-10, -10), Eigen::Vector2f(10, -10), Eigen::Vector2f(10, 10),
                   Eigen::Vector2f(-10, 10)};
  clear.polygon_size = 4;
  ASSERT_TRUE(pipe.submit_edit(clear));
  // ... and force one surface in: a wall 2 m ahead of the start, seen from the start.
  MapEdit wall;
  wall.kind = MapEdit::Kind::ForceSurface;
  wall.a = {2.0f, -0.5f};
  wall.b = {2.0f, 0.5f};
  wall.side_normal = {-1.0f, 0.0f};
  ASSERT_TRUE(pipe.submit_edit(wall));
  pipe.finish();  // edits submitted after the last scan are applied when the stage drains
  EXPECT_EQ(pipe.stats().map_edits, 2u);
  const auto grid = pipe.occupancy();
  ASSERT_TRUE(grid);
  // Only the forced wall is left: every occupied cell lies on it.
  int occupied = 0;
  for (int y = 0; y < grid->height; ++y) {
    for (int x = 0; x < grid->width; ++x) {
      if (grid->at(x, y) != slam::Occupancy::kOccupied) continue;
      ++occupied;
      const float wx = grid->origin.x() + (x + 0.5f) * grid->resolution;
      const float wy = grid->origin.y() + (y + 0.5f) * grid->resolution;
      EXPECT_NEAR(wx, 2.0f, 0.05f);
      EXPECT_LE(std::abs(wy), 0.55f);
    }
  }
  EXPECT_GT(occupied, 10);
}

TEST(Pipeline2d, FiltersOffMapsTheFirstEchoOnly) {
  const auto scans = office_scans(40);
  Pipeline2dOptions options;
  options.filters = false;
  const RunResult r = run(scans, options);
  EXPECT_EQ(r.stats.slam.processed, 40u);
  EXPECT_EQ(r.stats.rejected_registrations, 0u);
}

}  // namespace
}  // namespace refmap::pipeline
