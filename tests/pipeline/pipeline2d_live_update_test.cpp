// Issue 15: a live map update is computed aside on a copy of the map (copy_map(), on the
// Post-Filter's thread here played by a test thread) and written by the SLAM thread a budget of
// cells per scan while scans flow; one computed against an earlier epoch (a reset since) is
// dropped whole and reported back.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <thread>

#include "pipeline/pipeline2d.hpp"
#include "slam/tsd_edit.hpp"
#include "tests/support/scene_scans.hpp"

namespace refmap::pipeline {
namespace {

using refmap::test_support::office_scans;

class Feeder {
 public:
  Feeder(Pipeline2d& pipe, const std::vector<scip::Scan>& scans) : pipe_(pipe), scans_(scans) {}
  void feed(std::size_t to) {
    for (; next_ < to; ++next_) {
      pipe_.on_scan(scip::TimedScan{scans_[next_], static_cast<std::int64_t>(next_) * 25'000'000,
                                    static_cast<std::uint64_t>(next_) * 25,
                                    scans_[next_].timestamp_ms});
    }
  }
  void wait_processed(std::uint64_t n) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (pipe_.stats().slam.processed < n && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  // Feeds up to scan `to` and waits until the SLAM stage processed them.
  void feed_processed(std::size_t to) {
    feed(to);
    wait_processed(to);
  }

 private:
  Pipeline2d& pipe_;
  const std::vector<scip::Scan>& scans_;
  std::size_t next_ = 0;
};

// The update: the room within 3 m of the start reset to unknown (what a mirror's erase does).
// One object's update: the copy edited, as the changes from the copy (what MapUpdater submits).
std::shared_ptr<MapEdit::DeltaUpdate> delta_of(const MapCopy& copy, const slam::TsdGrid& edited,
                                               std::uint64_t id) {
  auto delta = std::make_shared<MapEdit::DeltaUpdate>();
  delta->id = id;
  delta->revision = copy.revision;
  delta->epoch = copy.epoch;
  delta->changes = slam::diff(copy.grid, edited);
  delta->objects = 1;
  return delta;
}

std::shared_ptr<MapEdit::DeltaUpdate> erase_delta(const MapCopy& copy, std::uint64_t id) {
  slam::TsdGrid edited = copy.grid;
  const std::vector<Eigen::Vector2f> box = {
      {-3.0f, -3.0f}, {3.0f, -3.0f}, {3.0f, 3.0f}, {-3.0f, 3.0f}};
  slam::clear_region(edited, box);
  return delta_of(copy, edited, id);
}

// The copy is taken after a scan the SLAM thread processes once it was asked for.
std::shared_ptr<const MapCopy> copy_while_feeding(Pipeline2d& pipe, Feeder& feeder,
                                                  std::size_t& fed) {
  auto copy = std::async(std::launch::async, [&] { return pipe.copy_map(); });
  while (copy.wait_for(std::chrono::milliseconds(2)) != std::future_status::ready) {
    feeder.feed_processed(++fed);
  }
  return copy.get();
}

// Backpressure: no scan is dropped, so the counts below are exact.
Pipeline2dOptions lossless_options() {
  Pipeline2dOptions options;
  options.overload = OverloadPolicy::Backpressure;
  return options;
}

// The first 40 scans processed, then the map copied while more scans flow; `fed`: the scans fed
// so far.
std::shared_ptr<const MapCopy> copy_after_40_scans(Pipeline2d& pipe, Feeder& feeder,
                                                   std::size_t& fed) {
  fed = 40;
  feeder.feed_processed(fed);
  return copy_while_feeding(pipe, feeder, fed);
}

// A pipeline fed the office's first `n` scans, its map copied after the first 40
// (copy_after_40_scans) while more flow.
struct LiveRun {
  explicit LiveRun(std::size_t n, const Pipeline2dOptions& options = lossless_options())
      : scans(office_scans(n)), pipe(options), feeder(pipe, scans) {
    copy = copy_after_40_scans(pipe, feeder, fed);
  }
  std::vector<scip::Scan> scans;
  Pipeline2d pipe;
  Feeder feeder;
  std::size_t fed = 0;  // the scans fed so far
  std::shared_ptr<const MapCopy> copy;
};

MapEdit apply_delta(std::shared_ptr<MapEdit::DeltaUpdate> delta) {
  MapEdit edit;
  edit.kind = MapEdit::Kind::ApplyDelta;
  edit.delta = std::move(delta);
  return edit;
}

TEST(Pipeline2dLiveUpdate, ADeltaIsWrittenABudgetOfCellsPerScanAndReportedBack) {
  Pipeline2dOptions options = lossless_options();
  constexpr std::size_t kBudget = 500;
  options.update_cells_per_scan = kBudget;
  LiveRun run(240, options);
  ASSERT_TRUE(run.copy);
  EXPECT_GE(run.copy->revision, 40u);  // the map after scan 40 or a later one
  EXPECT_LE(run.copy->revision, run.fed);
  const auto delta = erase_delta(*run.copy, 7);
  const std::size_t n = delta->changes.size();
  const std::size_t slices = (n + kBudget - 1) / kBudget;
  ASSERT_GT(n, 10 * kBudget);
  ASSERT_LT(run.fed + slices + 10, run.scans.size());  // the delta is done while scans flow
  ASSERT_TRUE(run.pipe.submit_edit(apply_delta(delta)));
  run.feeder.feed_processed(run.scans.size());
  const LiveUpdateStats u = run.pipe.stats().live_updates;
  EXPECT_EQ(u.map_copies, 1u);
  EXPECT_EQ(u.updates_applied, 1u);
  EXPECT_EQ(u.updates_dropped, 0u);
  EXPECT_EQ(u.slices, slices);  // never more than the budget in one scan
  EXPECT_EQ(u.cells_applied + u.cells_conflicted, n);
  EXPECT_EQ(u.cells_pending, 0u);
  const auto outcome = run.pipe.take_outcome();
  ASSERT_TRUE(outcome);
  EXPECT_EQ(outcome->id, 7u);
  EXPECT_FALSE(outcome->dropped);
  EXPECT_EQ(outcome->applied, u.cells_applied);
  EXPECT_EQ(outcome->conflicts, u.cells_conflicted);
  EXPECT_GE(outcome->scans_in_flight, slices - 1);  // one slice per scan
  EXPECT_FALSE(run.pipe.take_outcome());
  run.pipe.finish();
}

TEST(Pipeline2dLiveUpdate, ADeltaComputedBeforeAResetIsDroppedWhole) {
  LiveRun run(120);
  ASSERT_TRUE(run.copy);
  MapEdit reset;
  reset.kind = MapEdit::Kind::Reset;
  ASSERT_TRUE(run.pipe.submit_command(reset));
  run.feeder.feed_processed(++run.fed);
  ASSERT_EQ(run.pipe.stats().map_resets, 1u);
  ASSERT_TRUE(run.pipe.submit_edit(apply_delta(erase_delta(*run.copy, 3))));
  run.feeder.feed_processed(run.scans.size());
  const LiveUpdateStats u = run.pipe.stats().live_updates;
  EXPECT_EQ(u.updates_dropped, 1u);
  EXPECT_EQ(u.updates_applied, 0u);
  EXPECT_EQ(u.cells_applied, 0u);
  const auto outcome = run.pipe.take_outcome();
  ASSERT_TRUE(outcome);
  EXPECT_EQ(outcome->id, 3u);
  EXPECT_TRUE(outcome->dropped);
  run.pipe.finish();
  // After finish nothing waits for a copy.
  EXPECT_EQ(run.pipe.copy_map(), nullptr);
}

// A pane 0.8 m ahead of the start, across the robot's view: SLAM's beams go on through it (in
// the scene there is nothing there), as through glass, or through a mirror before it is known.
constexpr float kPaneX = 0.8f;
const Eigen::Vector2f kPaneA{kPaneX, -0.3f}, kPaneB{kPaneX, 0.3f}, kPaneFront{-1.0f, 0.0f};

// Of the cells the pane crosses, the fraction the map shows occupied (or next to one).
double pane_occupied(const slam::OccupancyGrid& map) {
  int on = 0, total = 0;
  for (float y = kPaneA.y(); y <= kPaneB.y(); y += map.resolution) {
    ++total;
    const int cx = static_cast<int>(std::floor((kPaneX - map.origin.x()) / map.resolution));
    const int cy = static_cast<int>(std::floor((y - map.origin.y()) / map.resolution));
    bool occupied = false;
    for (int dx = -1; dx <= 1 && !occupied; ++dx) {
      const int x = cx + dx;
      if (x < 0 || x >= map.width || cy < 0 || cy >= map.height) continue;
      occupied = map.at(x, cy) == slam::Occupancy::kOccupied;
    }
    on += occupied ? 1 : 0;
  }
  return total > 0 ? static_cast<double>(on) / total : 0.0;
}

// The pane forced into the copy, applied live after 40 scans; then the rest of the scans. With
// `keep_surface`, the delta names the pane as its object's surface (what MapUpdater does).
double pane_after_the_run(bool keep_surface) {
  LiveRun run(160);
  EXPECT_TRUE(run.copy);
  if (!run.copy) return -1.0;
  const Eigen::Vector2f at = run.copy->grid.to_grid({kPaneX, 0.0f});
  const slam::TsdCell* before = run.copy->grid.cell(static_cast<int>(std::floor(at.x())),
                                                    static_cast<int>(std::floor(at.y())));
  EXPECT_TRUE(before != nullptr && before->weight > 0.0f && before->tsd > 0.0f)
      << "the pane is meant to stand in free space the robot sees";
  slam::TsdGrid edited = run.copy->grid;
  const slam::ForcedSurface pane{kPaneA, kPaneB, kPaneFront, {}};
  std::vector<Eigen::Vector2i> scratch;
  slam::force_surface(edited, pane, scratch);
  const auto delta = delta_of(*run.copy, edited, 1);
  if (keep_surface) delta->surfaces.push_back(pane);
  EXPECT_TRUE(run.pipe.submit_edit(apply_delta(delta)));
  run.feeder.feed_processed(run.scans.size());
  run.pipe.finish();
  EXPECT_EQ(run.pipe.stats().live_updates.updates_applied, 1u);
  EXPECT_EQ(run.pipe.stats().live_updates.surfaces_forced > 0, keep_surface);
  const auto map = run.pipe.occupancy();
  EXPECT_TRUE(map);
  return map ? pane_occupied(*map) : -1.0;
}

// What a live update's object surface meets: the scans SLAM integrates around and after it cross
// the pane's line and wear it away (without the surface kept: most of it is gone); the surface
// forced again when the delta ends and when the stage ends stays whole, as in a lossless run.
TEST(Pipeline2dLiveUpdate, AnObjectsSurfaceOutlastsTheScansThatCrossItsLine) {
  EXPECT_LT(pane_after_the_run(/*keep_surface=*/false), 0.5);
  EXPECT_GE(pane_after_the_run(/*keep_surface=*/true), 0.95);
}

}  // namespace
}  // namespace refmap::pipeline
