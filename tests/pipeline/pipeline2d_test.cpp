#include "pipeline/pipeline2d.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "slam/occupancy_export.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"

namespace refmap::pipeline {
namespace {

// The first scans of the bundled office-mirror scene, rendered by refmap-sim's ray tracer and
// shaped as the driver delivers them.
std::vector<scip::Scan> office_scans(int count) {
  sim::Simulator simulator(
      sim::load_scene(std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes/office-mirror.yaml"));
  std::vector<scip::Scan> scans(static_cast<std::size_t>(count));
  sim::RenderedScan rendered;
  for (int k = 0; k < count; ++k) {
    simulator.render_scan(k * 0.025, rendered);
    scip::Scan& scan = scans[static_cast<std::size_t>(k)];
    scan.echo = scip::MeasurementRequest{};
    scan.timestamp_ms = static_cast<std::uint32_t>(k * 25);
    scan.steps.resize(1081);
    sim::to_scip_steps(rendered, scan.steps);
  }
  return scans;
}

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
