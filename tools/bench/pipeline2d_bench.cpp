// The whole 2D path on the bundled scenes (issue 4): a capture of each scene is rendered once
// (refmap-sim's ray tracer, encoded as the sensor sends it), then replayed as fast as possible
// through the real ReplaySource -> Pipeline2d (Pre-Filter -> TSD-SLAM), lossless.
// Reports the replay speed as a multiple of real time, per-stage median / p99 and resident memory.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "drivers/scip/replay_source.hpp"
#include "pipeline/pipeline2d.hpp"
#include "tools/bench/scene_capture.hpp"

namespace {

using namespace refmap;

using bench::SceneCapture;
using bench::capture_of;
using bench::resident_mib;

// The map grows with the area seen (issue 14): drive-by's 31.5 m pass no longer needs a larger
// slam2d.size_exp.
void BM_Replay2d(benchmark::State& state, const std::string& scene_name, bool filters) {
  const SceneCapture capture = capture_of(scene_name);
  pipeline::PipelineStats stats;
  double rss = 0;
  std::uint64_t scans = 0;
  for (auto _ : state) {
    pipeline::Pipeline2dOptions options;
    options.filters = filters;
    options.overload = pipeline::OverloadPolicy::Backpressure;
    pipeline::Pipeline2d pipe(options);
    scip::ReplaySource source(capture.file, scip::ReplayOptions{}, pipe);
    const auto start = std::chrono::steady_clock::now();
    scans = source.run().scans;
    pipe.finish();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(wall);
    state.counters["x_realtime"] = capture.duration_s / wall;
    stats = pipe.stats();
    rss = resident_mib();
  }
  state.counters["scans"] = static_cast<double>(scans);
  state.counters["prefilter_med_us"] = stats.prefilter.latency.median_us;
  state.counters["prefilter_p99_us"] = stats.prefilter.latency.p99_us;
  state.counters["raycast_med_us"] = stats.raycast.median_us;
  state.counters["registration_med_us"] = stats.registration.median_us;
  state.counters["push_med_us"] = stats.push.median_us;
  state.counters["slam_med_us"] = stats.slam.latency.median_us;
  state.counters["slam_p99_us"] = stats.slam.latency.p99_us;
  state.counters["path_med_us"] = stats.prefilter.latency.median_us + stats.slam.latency.median_us;
  state.counters["path_p99_us"] = stats.prefilter.latency.p99_us + stats.slam.latency.p99_us;
  state.counters["rejected"] = static_cast<double>(stats.rejected_registrations);
  state.counters["rss_mib"] = rss;
  state.counters["map_mib"] = static_cast<double>(stats.map.bytes) / (1024.0 * 1024.0);
  state.counters["map_refused_cells"] = static_cast<double>(stats.map.refused_cells);
}

BENCHMARK_CAPTURE(BM_Replay2d, office_mirror, std::string("office-mirror"), true)
    ->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Replay2d, corridor_glass, std::string("corridor-glass"), true)
    ->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Replay2d, drive_by, std::string("drive-by"), true)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Replay2d, office_mirror_filters_off, std::string("office-mirror"), false)
    ->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
