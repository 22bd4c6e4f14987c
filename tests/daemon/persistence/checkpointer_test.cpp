#include "daemon/persistence/checkpointer.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <thread>

#include "tests/daemon/persistence/persistence_support.hpp"
#include "tests/daemon/persistence/pipeline_runs.hpp"

#include "tests/support/eventually.hpp"

namespace refmap::persistence {
namespace {

using namespace std::chrono_literals;
using testing::feed;
using testing::ScratchDir;
namespace fs = std::filesystem;

using refmap::testing::eventually;

TEST(CheckpointOptions, Validate) {
  EXPECT_EQ((CheckpointOptions{.directory = "/var/lib/refmap"}).validate(), "");
  EXPECT_EQ((CheckpointOptions{.directory = "/var/lib/refmap", .interval_s = 0.0}).validate(), "");
  EXPECT_NE((CheckpointOptions{}).validate().find("checkpoint.directory"), std::string::npos);
  EXPECT_NE((CheckpointOptions{.directory = "d", .interval_s = 0.5}).validate().find("checkpoint.interval_s: 0.5"), std::string::npos);
  EXPECT_NE((CheckpointOptions{.directory = "d", .interval_s = -1.0}).validate().find("interval_s"), std::string::npos);
  EXPECT_NE((CheckpointOptions{.directory = "d", .interval_s = std::nan("")}).validate().find("interval_s"), std::string::npos);
  CheckpointOptions t{.directory = "d"};
  t.state_timeout_s = 0.0;
  EXPECT_NE(t.validate().find("state_timeout_s"), std::string::npos);
}

class CheckpointerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    spdlog::set_level(spdlog::level::warn);
    scans_ = testing::office_scans(160);
  }
  static inline std::vector<scip::Scan> scans_;
};

// While scans stream in, a checkpoint request is served with the state after some scan,
// written through the store, and the shutdown checkpoint holds every scan.
TEST_F(CheckpointerTest, CheckpointsWhileRunningAndOnShutdown) {
  ScratchDir dir("checkpointer_running");
  pipeline::Pipeline2d pipe(testing::replay_options());
  std::atomic<int> calls{0};
  Checkpointer checkpointer(
      CheckpointOptions{.directory = dir.path().string(), .interval_s = 0.0},
      [&] {
        ++calls;
        return nlohmann::json::array({{{"id", 7}}});
      },
      {{"mode", "test"}});
  checkpointer.start(pipe);
  std::atomic<bool> stop{false};
  // The SLAM stage publishes a state after a scan: keep scans coming, slowly.
  std::thread feeder([&] {
    for (std::size_t k = 0; k < scans_.size() && !stop; ++k) {
      feed(pipe, scans_, k, k + 1);
      std::this_thread::sleep_for(2ms);
    }
  });
  ASSERT_TRUE(eventually([&] { return pipe.stats().slam.processed >= 20; }));
  checkpointer.request_now();
  ASSERT_TRUE(eventually([&] { return checkpointer.stats().written >= 1; }));
  const CheckpointerStats running = checkpointer.stats();
  feeder.join();
  pipe.finish();

  EXPECT_EQ(running.failures, 0u);
  EXPECT_GE(running.last_scans, 20u);
  EXPECT_GT(running.last_bytes, 100'000u);
  EXPECT_GT(running.last_unix_ns, 0);
  EXPECT_EQ(calls.load(), 1);
  const LoadResult mid = checkpointer.store().load(slam::TsdGridOptions{});
  ASSERT_EQ(mid.status, LoadStatus::Loaded);
  EXPECT_EQ(mid.checkpoint->state.scans, running.last_scans);
  EXPECT_EQ(mid.checkpoint->state.trajectory.size(), running.last_scans);
  EXPECT_EQ(mid.checkpoint->objects, nlohmann::json::array({{{"id", 7}}}));
  EXPECT_EQ(mid.checkpoint->metadata["mode"], "test");
  EXPECT_EQ(mid.checkpoint->metadata["scans"], running.last_scans);

  ASSERT_TRUE(checkpointer.final(pipe));
  const CheckpointerStats end = checkpointer.stats();
  EXPECT_EQ(end.written, 2u);
  EXPECT_EQ(end.last_scans, scans_.size());
  std::printf("[ figures  ] shutdown checkpoint of %zu scans: %zu tiles, %llu bytes, written in %.1f ms\n",
              scans_.size(), pipe.final_state()->grid.allocated_tiles(),
              static_cast<unsigned long long>(end.last_bytes), end.last_duration_ms);
  const LoadResult last = checkpointer.store().load(slam::TsdGridOptions{});
  ASSERT_EQ(last.status, LoadStatus::Loaded);
  EXPECT_TRUE(testing::same_cells(last.checkpoint->state.grid, pipe.final_state()->grid));

  // Nothing changed since: the second shutdown checkpoint is skipped.
  ASSERT_TRUE(checkpointer.final(pipe));
  EXPECT_EQ(checkpointer.stats().written, 2u);
  EXPECT_EQ(checkpointer.stats().skipped, 1u);
}

TEST_F(CheckpointerTest, PeriodicCheckpointsAndSkipsWhenNothingChanged) {
  ScratchDir dir("checkpointer_periodic");
  pipeline::Pipeline2d pipe(testing::replay_options());
  CheckpointOptions o{.directory = dir.path().string(), .interval_s = 1.0};
  o.state_timeout_s = 0.2;
  Checkpointer checkpointer(o);
  checkpointer.start(pipe);
  std::atomic<bool> stop{false};
  std::thread feeder([&] {
    for (std::size_t k = 0; k < scans_.size() && !stop; ++k) {
      feed(pipe, scans_, k, k + 1);
      std::this_thread::sleep_for(15ms);
    }
  });
  // One per second while scans arrive (the first after 1 s).
  const bool two = eventually([&] { return checkpointer.stats().written >= 2; });
  stop = true;
  feeder.join();
  ASSERT_TRUE(two);
  // Idle: scans processed, none arriving. One more attempt may catch the last scans (it times
  // out: nothing publishes the state), then every attempt is skipped.
  ASSERT_TRUE(eventually([&] { return checkpointer.stats().skipped + checkpointer.stats().timeouts >= 2; }));
  const CheckpointerStats idle = checkpointer.stats();
  EXPECT_EQ(idle.failures, 0u);
  EXPECT_LE(idle.timeouts, 1u);
  if (idle.timeouts == 1) {
    EXPECT_NE(idle.last_error.find("published no state"), std::string::npos);
  }
  pipe.finish();
  ASSERT_TRUE(checkpointer.final(pipe));
  const LoadResult last = checkpointer.store().load(slam::TsdGridOptions{});
  ASSERT_EQ(last.status, LoadStatus::Loaded);
  EXPECT_EQ(last.checkpoint->state.scans, pipe.stats().slam.processed);
}

TEST_F(CheckpointerTest, NoScansNoCheckpoint) {
  ScratchDir dir("checkpointer_empty");
  pipeline::Pipeline2d pipe(testing::replay_options());
  Checkpointer checkpointer(CheckpointOptions{.directory = dir.path().string(), .interval_s = 0.0});
  checkpointer.start(pipe);
  checkpointer.request_now();
  ASSERT_TRUE(eventually([&] { return checkpointer.stats().skipped >= 1; }));
  pipe.finish();
  ASSERT_TRUE(checkpointer.final(pipe));
  EXPECT_EQ(checkpointer.stats().written, 0u);
  EXPECT_FALSE(fs::exists(checkpointer.store().path()));
}

TEST_F(CheckpointerTest, AFailedWriteIsCountedAndReported) {
  ScratchDir dir("checkpointer_fail");
  // The state directory's name is taken by a file: every write fails.
  const fs::path blocked = dir.path() / "state";
  { std::ofstream(blocked) << "x"; }
  pipeline::Pipeline2d pipe(testing::replay_options());
  feed(pipe, scans_, 0, 10);
  pipe.finish();
  Checkpointer checkpointer(CheckpointOptions{.directory = blocked.string(), .interval_s = 0.0});
  EXPECT_FALSE(checkpointer.final(pipe));
  EXPECT_EQ(checkpointer.stats().failures, 1u);
  EXPECT_NE(checkpointer.stats().last_error.find("state"), std::string::npos);
}

}  // namespace
}  // namespace refmap::persistence
