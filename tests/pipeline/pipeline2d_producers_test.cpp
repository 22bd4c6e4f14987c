// Issue 16: Pipeline2d's map edits come from two threads, the Post-Filter's (object updates)
// and the command thread's (POST /reset). Each has a single-producer queue of its own; the SLAM
// thread is the only consumer of both. Driven here by two real producer threads while scans
// flow: every accepted submission is applied exactly once (with one queue shared by two
// producers, items were lost and others popped twice: 82,542 pops from 82,489 pushes).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "pipeline/pipeline2d.hpp"
#include "tests/support/scene_scans.hpp"

namespace refmap::pipeline {
namespace {

using refmap::test_support::office_scans;

TEST(Pipeline2dProducers, EditsAndResetsFromTwoThreadsAreEachAppliedOnce) {
  const auto scans = office_scans(120);
  Pipeline2dOptions options;
  options.overload = OverloadPolicy::Backpressure;
  Pipeline2d pipe(options);
  // The first scan founds the map, so that edits are applied while the scans flow.
  pipe.on_scan(scip::TimedScan{scans[0], 0, 0, scans[0].timestamp_ms});

  std::atomic<bool> go{false};
  std::atomic<std::uint64_t> edits_accepted{0}, resets_accepted{0};
  constexpr int kEdits = 4000, kResets = 12;
  std::thread postfilter([&] {  // the Post-Filter's role: object updates
    while (!go.load()) std::this_thread::yield();
    MapEdit wall;
    wall.kind = MapEdit::Kind::ForceSurface;
    wall.a = {2.0f, -0.5f};
    wall.b = {2.0f, 0.5f};
    wall.side_normal = {-1.0f, 0.0f};
    for (int i = 0; i < kEdits; ++i) {
      if (pipe.submit_edit(wall)) edits_accepted.fetch_add(1);
      if (i % 64 == 0) std::this_thread::yield();
    }
  });
  std::thread http([&] {  // the server's role: POST /reset
    while (!go.load()) std::this_thread::yield();
    MapEdit reset;
    reset.kind = MapEdit::Kind::Reset;
    for (int i = 0; i < kResets; ++i) {
      if (pipe.submit_command(reset)) resets_accepted.fetch_add(1);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  go = true;
  for (std::size_t k = 1; k < scans.size(); ++k) {
    pipe.on_scan(scip::TimedScan{scans[k], static_cast<std::int64_t>(k) * 25'000'000,
                                 static_cast<std::uint64_t>(k) * 25, scans[k].timestamp_ms});
  }
  postfilter.join();
  http.join();
  pipe.finish();
  pipe.apply_pending_edits();
  const PipelineStats s = pipe.stats();
  EXPECT_GT(edits_accepted.load(), 0u);
  EXPECT_GT(resets_accepted.load(), 0u);
  EXPECT_EQ(s.map_edits, edits_accepted.load() + resets_accepted.load());
  EXPECT_EQ(s.map_resets, resets_accepted.load());
  EXPECT_EQ(s.map_edits_refused,
            (kEdits - edits_accepted.load()) + (kResets - resets_accepted.load()));
  EXPECT_EQ(s.slam.processed, scans.size());
}

}  // namespace
}  // namespace refmap::pipeline
