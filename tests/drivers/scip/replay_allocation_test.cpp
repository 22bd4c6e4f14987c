// The replay path must not allocate per scan once warmed up. Counts operator new calls in this
// test binary (test-only global state: the replacement is binary-wide, so it is the only one in
// refmap_scip_tests).
#include <gtest/gtest.h>

#include "tools/bench/allocation_counter.hpp"
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/replay_source.hpp"
#include "drivers/scip/reply_encoder.hpp"

using refmap::bench::g_allocations;

namespace refmap::scip {
namespace {

// Notes the allocation count at every scan, allocation-free itself (reserved up front).
class CountingSink : public ScanSink {
 public:
  CountingSink() { counts.reserve(1000); }
  void on_scan(const TimedScan&) override { counts.push_back(g_allocations.load()); }
  std::vector<std::size_t> counts;
};

TEST(ReplayAllocation, NoAllocationPerScanAfterWarmUp) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("refmap_replay_alloc_" + std::to_string(::getpid()) + ".refcap");
  {
    // Full NE scans (1081 steps, two echoes on some), each in two records.
    MeasurementRequest request;
    std::vector<StepEchoes> steps(static_cast<std::size_t>(request.step_count()));
    for (std::size_t i = 0; i < steps.size(); ++i) {
      steps[i].count = i % 5 == 0 ? 2 : 1;
      steps[i].echo[0] = Echo{static_cast<std::uint32_t>(500 + i), 1000};
      steps[i].echo[1] = Echo{static_cast<std::uint32_t>(4000 + i), 300};
    }
    CaptureWriter w(path);
    w.on_connected(0);
    std::string reply, scratch;
    for (int k = 0; k < 200; ++k) {
      reply.clear();
      append_scan_reply(reply, echo_text(request), "99", static_cast<std::uint32_t>(k * 25),
                        traits(request.kind), steps, scratch);
      const std::int64_t t = (k + 1) * 25'000'000LL;
      w.on_bytes(Direction::FromSensor, t - 1000, std::string_view(reply).substr(0, 3000));
      w.on_bytes(Direction::FromSensor, t, std::string_view(reply).substr(3000));
    }
  }
  for (ReplayClock clock : {ReplayClock::Receive, ReplayClock::SensorStamp}) {
    CountingSink sink;
    ReplayOptions options;
    options.clock = clock;
    const auto report = ReplaySource(path, options, sink).run();
    ASSERT_EQ(report.scans, 200u);
    ASSERT_EQ(sink.counts.size(), 200u);
    EXPECT_GT(sink.counts[0], 0u);  // the counter works: opening and warm-up allocate
    EXPECT_EQ(sink.counts.back() - sink.counts[5], 0u) << "allocations after warm-up";
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace refmap::scip
