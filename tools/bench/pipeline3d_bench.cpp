// The whole 3D path per sweep (issue 7): Pipeline3d fed with refmap-sim's room-mirror-3d
// (rendered in-process by tools/sim/world3d: 120 scans of 1081 beams per half turn, about 130000
// beams, 3 s of data at 10 rpm), the robot standing where the scene puts it. Each iteration feeds
// three half turns through a fresh pipeline in Backpressure (every scan processed) and finishes
// it (the last sweep, the final Post-Filter run, the final snapshot).
//
// Counters (the work runs on the pipeline's own threads, so the process CPU time is measured,
// not the benchmark thread's):
//   cpu_ms_per_sweep   process CPU per sweep, all stages and threads (one core's budget: 3000 ms)
//   headroom           3000 ms / cpu_ms_per_sweep (the issue asks for at least 5)
//   assembly_ms        median per-scan assembly x 120 scans
//   prefilter_ms, insertion_ms, postfilter_ms   medians per sweep / per run
//   map_MiB, history_MiB, peak_rss_MiB
//   handoff_ms         median per sweep: the filtered sweep built for the map thread (cloud,
//                      mapping points, the copy the Post-Filter's history takes)
//   publish_ms         median per snapshot (the cloud, the objects and the encodings asked for)
// Args {filters, postfilter, snapshot_every_sweeps, pulled}: {1, 0, 0, 0} the per-sweep path with
// the Pre-Filter; {1, 1, 0, 0} plus the Post-Filter's history and its final run; {1, 0, 1, 0} with
// a snapshot per sweep (the daemon's default) that nobody pulls; {1, 0, 1, 1} with a client
// pulling map3d.bt every sweep, {1, 0, 1, 3} also the occupied centres (cloud.pcd?source=map,
// status, live clients): the Map3dParts asked for before each sweep; {0, 0, 0, 0} the naive
// baseline. The final snapshot always carries every part.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <thread>
#include <fstream>
#include <string>
#include <vector>

#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "tools/bench/allocation_counter.hpp"
#include "tools/sim/scip_steps.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/rig.hpp"
#include "tools/sim/world3d/scene3d.hpp"

namespace {

using namespace refmap;

constexpr int kSweeps = 3;
constexpr int kScans = 120 * kSweeps;  // the third half turn is emitted by finish()

struct Recorded {
  sim3d::Scene3d scene;
  std::vector<scip::Scan> scans;
};

const Recorded& recorded() {
  static const Recorded r = [] {
    Recorded out;
    out.scene = sim3d::load_scene3d(std::string(REFMAP_SOURCE_DIR) + "/config/scenes/room-mirror-3d.yaml");
    const sim3d::Simulator3d simulator(out.scene);
    const sim3d::ConstantRateRig rig(out.scene.rig);
    sim3d::RenderedScan3 rendered;
    out.scans.resize(kScans);
    for (int k = 0; k < kScans; ++k) {
      simulator.render_scan(k * out.scene.scanner.scan_period_s, rig, rendered);
      scip::Scan& s = out.scans[static_cast<std::size_t>(k)];
      s.echo.kind = scip::Measurement::NE;
      s.echo.start_step = rendered.first_step;
      s.echo.end_step = rendered.first_step + static_cast<int>(rendered.beams.size()) - 1;
      s.steps.resize(rendered.beams.size());
      sim::to_scip_steps(rendered, std::span<scip::StepEchoes>(s.steps));
    }
    return out;
  }();
  return r;
}

double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double peak_rss_mib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

// The recorded scene's rig at its constant rate, the robot standing at the trajectory's start.
pipeline::Pipeline3dOptions standing_rig(const Recorded& rec) {
  pipeline::Pipeline3dOptions options;
  options.rig.mount = {rec.scene.rig.mount.x, rec.scene.rig.mount.y, rec.scene.rig.mount.z};
  options.angle_source = pipeline::RigAngleSource::ConstantRate;
  options.constant_rpm = rec.scene.rig.rpm;
  options.localisation = pipeline::Localisation::Fixed;
  const sim::Pose2 start = rec.scene.trajectory.pose_at(0.0);
  options.fixed_pose = {start.x, start.y, start.yaw};
  return options;
}

void BM_Pipeline3dSweep(benchmark::State& state) {
  const Recorded& rec = recorded();
  pipeline::Pipeline3dOptions options = standing_rig(rec);
  options.filters = state.range(0) != 0;
  options.postfilter = state.range(1) != 0;
  options.snapshot_every_sweeps = static_cast<int>(state.range(2));  // 0: the final one only
  const auto pulled = static_cast<unsigned>(state.range(3));
  double cpu_ms = 0.0;
  pipeline::Pipeline3dStats stats;
  for (auto _ : state) {
    const double before = process_cpu_ms();
    // A client that pulls every sweep: each publication asks for the next one's parts.
    std::atomic<pipeline::Pipeline3d*> self{nullptr};
    auto listener = [&self, pulled](const std::shared_ptr<const pipeline::Map3dSnapshot>&) {
      if (pipeline::Pipeline3d* p = self.load(); p && pulled != 0) p->request_map_parts(pulled);
    };
    pipeline::Pipeline3d pipe(options, nullptr, nullptr, nullptr, listener);
    self.store(&pipe);
    if (pulled != 0) pipe.request_map_parts(pulled);
    for (int k = 0; k < kScans; ++k) {
      pipe.on_scan(scip::TimedScan{rec.scans[static_cast<std::size_t>(k)], static_cast<std::int64_t>(k) * 25'000'000,
                                   5000 + 25 * static_cast<std::uint64_t>(k), 0});
    }
    pipe.finish();
    cpu_ms = process_cpu_ms() - before;
    stats = pipe.stats();
    benchmark::DoNotOptimize(pipe.snapshot());
  }
  const double sweeps = static_cast<double>(std::max<std::uint64_t>(stats.sweeps, 1));
  state.counters["sweeps"] = static_cast<double>(stats.sweeps);
  state.counters["cpu_ms_per_sweep"] = cpu_ms / sweeps;
  state.counters["headroom"] = 3000.0 / (cpu_ms / sweeps);
  state.counters["assembly_ms"] = stats.assembly.median_us * 120.0 * 1e-3;
  state.counters["prefilter_ms"] = stats.prefilter.median_us * 1e-3;
  state.counters["insertion_ms"] = stats.insertion.median_us * 1e-3;
  state.counters["postfilter_ms"] = stats.postfilter.median_us * 1e-3;
  state.counters["handoff_ms"] = stats.handoff.median_us * 1e-3;
  state.counters["publish_ms"] = stats.publish.median_us * 1e-3;
  state.counters["bt_made"] = static_cast<double>(stats.binary_encodings);
  state.counters["occupied_made"] = static_cast<double>(stats.occupied_encodings);
  state.counters["map_MiB"] = static_cast<double>(stats.map_bytes) / (1024.0 * 1024.0);
  state.counters["history_MiB"] = static_cast<double>(stats.history_bytes) / (1024.0 * 1024.0);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_Pipeline3dSweep)
    ->Args({1, 0, 0, 0})
    ->Args({1, 1, 0, 0})
    ->Args({1, 0, 1, 0})
    ->Args({1, 0, 1, 1})
    ->Args({1, 0, 1, 3})
    ->Args({0, 0, 0, 0})
    ->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// What a published snapshot costs, part by part, on the map of three sweeps (filters on): the
// OctoMap binary, the occupied leaf centres, the map's memory (a tree walk in OctoMap) and the
// copy of the latest sweep's cloud. Each part's CPU time on this thread (ms).
void BM_Snapshot3dParts(benchmark::State& state) {
  const Recorded& rec = recorded();
  pipeline::Pipeline3dOptions options = standing_rig(rec);
  options.postfilter = false;
  options.snapshot_every_sweeps = 0;
  pipeline::Pipeline3d pipe(options, nullptr, nullptr, nullptr);
  for (int k = 0; k < kScans; ++k) {
    pipe.on_scan(scip::TimedScan{rec.scans[static_cast<std::size_t>(k)], static_cast<std::int64_t>(k) * 25'000'000,
                                 5000 + 25 * static_cast<std::uint64_t>(k), 0});
  }
  pipe.finish();
  const slam3d::OccupancyMap3d& map = *pipe.map();
  const auto snap = pipe.snapshot();
  auto thread_cpu_ms = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  double bt = 0, centres = 0, memory = 0, cloud = 0;
  std::size_t bt_bytes = 0, n_centres = 0;
  for (auto _ : state) {
    double t = thread_cpu_ms();
    const std::string bytes = map.to_bt();
    bt += thread_cpu_ms() - t;
    t = thread_cpu_ms();
    const std::vector<Eigen::Vector3f> c = map.occupied_centres();
    centres += thread_cpu_ms() - t;
    t = thread_cpu_ms();
    benchmark::DoNotOptimize(map.memory_bytes());
    memory += thread_cpu_ms() - t;
    t = thread_cpu_ms();
    const std::vector<pipeline::CloudPoint3> copy = snap->cloud;
    cloud += thread_cpu_ms() - t;
    bt_bytes = bytes.size();
    n_centres = c.size();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["bt_ms"] = bt / n;
  state.counters["centres_ms"] = centres / n;
  state.counters["memory_ms"] = memory / n;
  state.counters["cloud_copy_ms"] = cloud / n;
  state.counters["bt_MiB"] = static_cast<double>(bt_bytes) / (1024.0 * 1024.0);
  state.counters["centres"] = static_cast<double>(n_centres);
  state.counters["cloud_points"] = static_cast<double>(snap->cloud.size());
}
BENCHMARK(BM_Snapshot3dParts)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

// Heap allocations per scan in steady state, on every thread (the counter replaces the global
// operator new): scans 10..119 of the first half turn, after they have all been placed; no
// sweep is emitted meanwhile (scan 120 would cut it), so the Pre-Filter (PCL allocates per
// sweep) does not run. Scan 119 lies within 2 deg of pi: it is mirrored and handed to the sink,
// as the daemon hands it to the 2D pipeline. Expected: 0.
class NullSink final : public scip::ScanSink {
 public:
  void on_scan(const scip::TimedScan& scan) override { benchmark::DoNotOptimize(scan.host_time_ns); }
};

void BM_Pipeline3dPerScanAllocations(benchmark::State& state) {
  const Recorded& rec = recorded();
  pipeline::Pipeline3dOptions options;
  options.angle_source = pipeline::RigAngleSource::ConstantRate;
  options.localisation = pipeline::Localisation::Fixed;
  options.fixed_pose = {3.0, 2.5, 0.0};
  options.snapshot_every_sweeps = 0;
  double per_scan = 0.0;
  for (auto _ : state) {
    NullSink sink;
    pipeline::Pipeline3d pipe(options, nullptr, &sink, nullptr);
    auto feed = [&](int k) {
      pipe.on_scan(scip::TimedScan{rec.scans[static_cast<std::size_t>(k)], static_cast<std::int64_t>(k) * 25'000'000,
                                   5000 + 25 * static_cast<std::uint64_t>(k), 0});
    };
    auto wait_placed = [&](std::uint64_t n) {
      while (pipe.stats().sweep_counters.scans < n) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    };
    for (int k = 0; k < 10; ++k) feed(k);
    wait_placed(10);
    const std::size_t before = bench::g_allocations.load();
    for (int k = 10; k < 120; ++k) feed(k);
    wait_placed(120);
    per_scan = static_cast<double>(bench::g_allocations.load() - before) / 110.0;
    state.counters["forwarded"] = static_cast<double>(pipe.stats().horizontal_forwarded);
    pipe.finish();
  }
  state.counters["allocations_per_scan"] = per_scan;
}
BENCHMARK(BM_Pipeline3dPerScanAllocations)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
