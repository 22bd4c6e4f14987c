// Checkpoint, then resume: a pipeline resumed from the loaded checkpoint and fed the remaining
// scans gives the map of a pipeline that ran straight through.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <cmath>

#include "daemon/persistence/checkpoint_store.hpp"
#include "daemon/persistence/checkpointer.hpp"
#include "slam/occupancy_export.hpp"
#include "tests/daemon/persistence/persistence_support.hpp"
#include "tests/daemon/persistence/pipeline_runs.hpp"

namespace refmap::persistence {
namespace {

using testing::feed;
using testing::ResultLog;
using testing::ScratchDir;
namespace fs = std::filesystem;

constexpr std::size_t kScans = 240;

struct Straight {
  std::shared_ptr<const pipeline::SlamState> state;
  std::vector<slam::ScanResult> results;
};

Straight straight_through(const std::vector<scip::Scan>& scans, const pipeline::Pipeline2dOptions& o) {
  ResultLog log;
  pipeline::Pipeline2d pipe(o, &log);
  feed(pipe, scans, 0, scans.size());
  pipe.finish();
  return {pipe.final_state(), log.results};
}

// Scans [0, k) in one pipeline, checkpointed through the store and loaded back; then a
// pipeline resumed from it gets [k, n).
struct Resumed {
  std::shared_ptr<const pipeline::SlamState> state;
  std::vector<slam::ScanResult> results;  // of the resumed pipeline
};

Resumed checkpoint_and_resume(const std::vector<scip::Scan>& scans, std::size_t k,
                              const pipeline::Pipeline2dOptions& o, const fs::path& dir) {
  {
    pipeline::Pipeline2d first(o);
    Checkpointer checkpointer(CheckpointOptions{.directory = dir.string(), .interval_s = 0.0, .resume = true});
    feed(first, scans, 0, k);
    first.finish();
    EXPECT_TRUE(checkpointer.final(first));
    EXPECT_EQ(checkpointer.stats().written, 1u);
  }
  const LoadResult loaded = CheckpointStore(dir).load(o.slam.grid);
  EXPECT_EQ(loaded.status, LoadStatus::Loaded);
  if (loaded.status != LoadStatus::Loaded) return {};
  EXPECT_EQ(loaded.checkpoint->state.scans, k);
  ResultLog log;
  pipeline::Pipeline2d resumed(o, &log, std::make_shared<pipeline::SlamState>(loaded.checkpoint->state));
  feed(resumed, scans, k, scans.size());
  resumed.finish();
  return {resumed.final_state(), log.results};
}

// Occupancy classes compared cell by cell over the union of both maps.
struct MapDifference {
  std::size_t compared = 0, differing = 0;
  double fraction() const { return compared ? static_cast<double>(differing) / static_cast<double>(compared) : 0.0; }
};
MapDifference compare_occupancy(const slam::TsdGrid& a, const slam::TsdGrid& b) {
  const slam::OccupancyGrid oa = slam::to_occupancy(a), ob = slam::to_occupancy(b);
  const auto cell_of = [](const slam::OccupancyGrid& g, int x, int y, int ox, int oy) {
    const int gx = x - ox, gy = y - oy;
    if (gx < 0 || gy < 0 || gx >= g.width || gy >= g.height) return slam::Occupancy::kUnknown;
    return g.at(gx, gy);
  };
  // Both grids are crops of the same cell lattice: offsets in whole cells.
  const auto offset = [&](const slam::OccupancyGrid& g, int axis) {
    return static_cast<int>(std::lround((g.origin[axis] - a.origin()[axis]) / a.cell_size()));
  };
  const int ax = offset(oa, 0), ay = offset(oa, 1), bx = offset(ob, 0), by = offset(ob, 1);
  MapDifference d;
  for (int y = std::min(ay, by); y < std::max(ay + oa.height, by + ob.height); ++y) {
    for (int x = std::min(ax, bx); x < std::max(ax + oa.width, bx + ob.width); ++x) {
      const slam::Occupancy ca = cell_of(oa, x, y, ax, ay), cb = cell_of(ob, x, y, bx, by);
      if (ca == slam::Occupancy::kUnknown && cb == slam::Occupancy::kUnknown) continue;
      ++d.compared;
      d.differing += ca != cb ? 1 : 0;
    }
  }
  return d;
}

class Resume : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    spdlog::set_level(spdlog::level::warn);
    scans_ = testing::office_scans(static_cast<int>(kScans));
  }
  static inline std::vector<scip::Scan> scans_;
};

// Identical is possible where the two runs' SLAM states agree in full: without the motion
// prior (motion_damping 0; a resume starts with zero velocity) and right after a push (a resume
// starts with the last push at the resumed pose and a stale model, as a push leaves them).
TEST_F(Resume, ResumingAfterAPushGivesTheIdenticalMap) {
  pipeline::Pipeline2dOptions o = testing::replay_options();
  o.slam.motion_damping = 0.0f;
  const Straight straight = straight_through(scans_, o);
  ASSERT_EQ(straight.results.size(), kScans);
  std::size_t k = 0;  // checkpoint after the first push in the second half
  for (std::size_t i = kScans / 2; i + 1 < kScans && k == 0; ++i) {
    if (straight.results[i].pushed && straight.results[i].accepted) k = i + 1;
  }
  ASSERT_GT(k, 0u) << "no push in the second half";
  ScratchDir dir("resume_identical");
  const Resumed resumed = checkpoint_and_resume(scans_, k, o, dir.path());
  ASSERT_TRUE(resumed.state);
  ASSERT_FALSE(resumed.results.empty());
  // TsdSlam2d::restore() keeps the scan count, so the first resumed scan is registered against
  // the restored map rather than founding a new one at the checkpoint's pose.
  EXPECT_FALSE(resumed.results.front().iterations == 0 && resumed.results.front().pushed)
      << "the first resumed scan founded the map instead of being registered";
  EXPECT_EQ(resumed.state->scans, kScans);
  EXPECT_TRUE(testing::same_cells(resumed.state->grid, straight.state->grid));
  EXPECT_EQ(slam::to_pgm(slam::to_occupancy(resumed.state->grid)),
            slam::to_pgm(slam::to_occupancy(straight.state->grid)));
  ASSERT_EQ(resumed.state->trajectory.size(), kScans);
  for (std::size_t i = 0; i < kScans; ++i) {
    EXPECT_EQ(resumed.state->trajectory[i].pose.x, straight.state->trajectory[i].pose.x) << i;
    EXPECT_EQ(resumed.state->trajectory[i].pose.y, straight.state->trajectory[i].pose.y) << i;
    EXPECT_EQ(resumed.state->trajectory[i].pose.yaw, straight.state->trajectory[i].pose.yaw) << i;
  }
}

// With the default options the motion prior restarts at zero after a resume, so the first
// resumed scans register from a different prediction: the map agrees within a tolerance.
TEST_F(Resume, ResumingAnywhereGivesTheSameMapWithinTolerance) {
  const pipeline::Pipeline2dOptions o = testing::replay_options();
  const Straight straight = straight_through(scans_, o);
  ScratchDir dir("resume_default");
  const Resumed resumed = checkpoint_and_resume(scans_, kScans / 2 + 7, o, dir.path());
  ASSERT_TRUE(resumed.state);
  EXPECT_EQ(resumed.state->scans, kScans);
  ASSERT_EQ(resumed.state->trajectory.size(), kScans);
  const MapDifference d = compare_occupancy(resumed.state->grid, straight.state->grid);
  const slam::Pose2& pa = resumed.state->pose;
  const slam::Pose2& pb = straight.state->pose;
  const double dpos = std::hypot(pa.x - pb.x, pa.y - pb.y);
  const double dyaw = std::abs(slam::wrap_angle(pa.yaw - pb.yaw));
  std::printf("[ figures  ] resume at scan %zu: %zu of %zu known cells differ (%.3f %%), final pose "
              "%.4f m / %.5f rad apart\n",
              kScans / 2 + 7, d.differing, d.compared, 100.0 * d.fraction(), dpos, dyaw);
  EXPECT_GT(d.compared, 10'000u);
  EXPECT_LT(d.fraction(), 0.02);  // 2 % of the known cells
  EXPECT_LT(dpos, 0.03);          // 3 cm
  EXPECT_LT(dyaw, 0.01);          // 0.6 degree
}

}  // namespace
}  // namespace refmap::persistence
