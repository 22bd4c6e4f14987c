// The Post-Filter's filter chain over a long history (issue 6: "post-filter time for a 10-minute
// history, and its memory"). corridor-glass's loop (102 s, a glass facade and a mirror) is driven
// again and again for 1, 5 and 10 minutes at 40 Hz: every scan rendered by refmap-sim's ray
// tracer, masked by the real Pre-Filter, with the true pose of the trajectory
// (tests/pipeline/postfilter/scene_history.hpp). Each loop renders with its own noise seed, so
// no two loops are the same scans. The histories are built once per process; each iteration
// runs the filter chain once on a fresh copy (a first run: no objects known yet).
// Reports run() time and the history's memory (bytes, and bytes per hour of operation).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <vector>
#include <map>
#include <memory>

#include "pipeline/postfilter/postfilter2d.hpp"
#include "tests/pipeline/postfilter/scene_history.hpp"

namespace {

using namespace refmap;
using namespace refmap::pipeline;
using namespace refmap::pipeline::postfilter;

constexpr double kRateHz = 40.0;

struct LongHistory {
  PostFilter2d filter;
  double duration_s = 0;
};

// Histories of 1, 5 and 10 minutes, built in one pass over 10 minutes of scans (the shorter
// ones are its first minutes).
const std::map<int, std::unique_ptr<LongHistory>>& histories() {
  static const auto built = [] {
    std::map<int, std::unique_ptr<LongHistory>> h;
    for (int minutes : {1, 5, 10}) h[minutes] = std::make_unique<LongHistory>();
    const sim::Scene base = sim::load_scene(testing::scene_file("corridor-glass.yaml"));
    const int total = 10 * 60 * static_cast<int>(kRateHz);
    auto masked = std::make_unique<MaskedScan>();
    slam::Pose2 pose;
    int k = 0;
    for (std::uint64_t loop = 0; k < total; ++loop) {
      sim::Scene scene = base;
      scene.seed = base.seed + loop;
      testing::SceneHistory rendered(std::move(scene), kRateHz);
      for (int local = 0; local < rendered.scan_count() && k < total; ++local, ++k) {
        *masked = rendered.masked(local, pose);
        // One history: sequences and times run on across loops.
        masked->sequence = static_cast<std::uint64_t>(k);
        masked->host_time_ns = static_cast<std::int64_t>(k * 1e9 / kRateHz);
        masked->sensor_time_ms = static_cast<std::uint64_t>(k * 1000.0 / kRateHz);
        for (auto& [minutes, history] : h) {
          if (k < minutes * 60 * static_cast<int>(kRateHz)) history->filter.add(*masked, pose);
        }
      }
      std::fprintf(stderr, "postfilter_bench: %d of %d scans rendered and stored (loop %llu)\n", k, total,
                   static_cast<unsigned long long>(loop + 1));
    }
    for (auto& [minutes, history] : h) history->duration_s = minutes * 60.0;
    return h;
  }();
  return built;
}

void BM_PostFilterRun(benchmark::State& state) {
  const LongHistory& history = *histories().at(static_cast<int>(state.range(0)));
  std::size_t objects = 0, mirrors = 0, glass = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto filter = std::make_unique<PostFilter2d>(history.filter);  // a first run every time
    state.ResumeTiming();
    const std::vector<ReflectiveObject>& found = filter->run();
    benchmark::DoNotOptimize(found.data());
    state.PauseTiming();
    objects = found.size();
    mirrors = glass = 0;
    for (const ReflectiveObject& o : found) {
      mirrors += o.kind == ObjectKind::kMirror;
      glass += o.kind == ObjectKind::kGlass;
    }
    filter.reset();
    state.ResumeTiming();
  }
  const HistoryMemory m = history.filter.history().memory();
  // Summaries and full scans grow with time; the valid grid with the explored area only.
  const double growing = static_cast<double>(m.scans * sizeof(ScanSummary) + m.full_bytes);
  state.counters["scans"] = static_cast<double>(m.scans);
  state.counters["full_scans"] = static_cast<double>(m.full_scans);
  state.counters["points"] = static_cast<double>(m.points);
  state.counters["objects"] = static_cast<double>(objects);  // corridor-glass: one glass, one mirror
  state.counters["mirrors"] = static_cast<double>(mirrors);
  state.counters["glass"] = static_cast<double>(glass);
  state.counters["history_bytes"] = static_cast<double>(m.total_bytes());
  state.counters["summary_bytes"] = static_cast<double>(m.summary_bytes);
  state.counters["full_bytes"] = static_cast<double>(m.full_bytes);
  state.counters["grid_bytes"] = static_cast<double>(m.grid_bytes);
  state.counters["bytes_per_hour"] = growing / history.duration_s * 3600.0;
}

BENCHMARK(BM_PostFilterRun)
    ->ArgName("minutes")
    ->Arg(1)
    ->Arg(5)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
