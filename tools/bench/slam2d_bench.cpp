// Per-scan cost of the 2D TSD-SLAM parts (raycast, registration, push) on 1081-beam synthetic
// scans of a 10 m x 7 m room, the robot moving 2 cm and 0.6 deg per scan (0.8 m/s, 24 deg/s at
// 40 Hz). Reports median and p99 per part in microseconds as counters, the share of scans that
// reused the previous model (no raycast) and heap allocations per scan after warm-up; target: the
// whole per-scan path under 2.5 ms median, no allocation per scan.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "slam/tsd_slam2d.hpp"
#include "tools/bench/allocation_counter.hpp"
#include "tools/bench/wall_scene.hpp"

namespace {

using refmap::bench::percentile;
using refmap::bench::Wall;
using refmap::slam::BeamGeometry;
using refmap::slam::Pose2;

const std::vector<Wall>& room() {
  static const std::vector<Wall> w = {
      {{-4, -3}, {6, -3}},    {{6, -3}, {6, 4}},      {{6, 4}, {-4, 4}},      {{-4, 4}, {-4, -3}},
      {{1, 1}, {1.6, 1}},     {{1.6, 1}, {1.6, 1.5}}, {{1.6, 1.5}, {1, 1.5}}, {{1, 1.5}, {1, 1}},
      {{-2, -3}, {-2, -1.5}}, {{3, 4}, {4, 2.8}}};
  return w;
}

std::vector<Eigen::Vector2f> scan(const Pose2& pose, const BeamGeometry& beams) {
  return refmap::bench::trace_scan(room(), pose, beams);
}

// Scans on a closed loop (ellipse) inside the room, precomputed.
std::vector<std::vector<Eigen::Vector2f>> loop_scans(const BeamGeometry& beams, int n) {
  std::vector<std::vector<Eigen::Vector2f>> scans;
  for (int k = 0; k < n; ++k) {
    const double u = 0.0035 * k;  // rad along the loop: ~2 cm a scan
    const Pose2 p{1.0 + 2.5 * std::cos(u) - 2.5, 1.8 * std::sin(u) - 0.8, u + 0.01 * k};
    scans.push_back(scan(p, beams));
  }
  return scans;
}

void BM_TsdSlam2dPerScan(benchmark::State& state) {
  const BeamGeometry beams;
  const auto scans = loop_scans(beams, 400);
  std::vector<double> raycast, registration, push, total;
  double reused = 0.0, allocations = 0.0, new_tiles = 0.0, timed = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    refmap::slam::TsdSlam2d slam(refmap::slam::TsdSlam2dOptions{}, beams);
    for (int k = 0; k < 20; ++k) slam.process(scans[static_cast<std::size_t>(k)]);  // warm-up
    raycast.clear();
    registration.clear();
    push.clear();
    total.clear();
    raycast.reserve(scans.size());
    registration.reserve(scans.size());
    push.reserve(scans.size());
    total.reserve(scans.size());
    state.ResumeTiming();
    const std::size_t allocations_before = refmap::bench::g_allocations.load();
    const std::size_t tiles_before = slam.map().allocated_tiles();
    for (std::size_t k = 20; k < scans.size(); ++k) {
      const auto r = slam.process(scans[k]);
      if (r.model_reused) {
        reused += 1.0;
      } else {
        raycast.push_back(static_cast<double>(r.raycast_us));
      }
      registration.push_back(static_cast<double>(r.registration_us));
      if (r.pushed) push.push_back(static_cast<double>(r.push_us));
      total.push_back(static_cast<double>(r.raycast_us + r.registration_us + r.push_us));
      benchmark::DoNotOptimize(r);
      timed += 1.0;
    }
    allocations += static_cast<double>(refmap::bench::g_allocations.load() - allocations_before);
    new_tiles += static_cast<double>(slam.map().allocated_tiles() - tiles_before);
    state.counters["rejected"] = static_cast<double>(slam.rejected());
    state.counters["wide_searches"] = static_cast<double>(slam.wide_searches());
  }
  state.counters["model_reused"] = timed > 0.0 ? reused / timed : 0.0;
  state.counters["allocs_per_scan"] = timed > 0.0 ? allocations / timed : 0.0;
  // Of which the first touch of a map partition (one allocation each, by design).
  state.counters["new_tiles_per_scan"] = timed > 0.0 ? new_tiles / timed : 0.0;
  state.counters["raycast_med_us"] = percentile(raycast, 0.5);  // scans that raycast
  state.counters["raycast_p99_us"] = percentile(raycast, 0.99);
  state.counters["register_med_us"] = percentile(registration, 0.5);
  state.counters["register_p99_us"] = percentile(registration, 0.99);
  state.counters["push_med_us"] = percentile(push, 0.5);
  state.counters["push_p99_us"] = percentile(push, 0.99);
  state.counters["scan_med_us"] = percentile(total, 0.5);
  state.counters["scan_p99_us"] = percentile(total, 0.99);
}
BENCHMARK(BM_TsdSlam2dPerScan)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_TsdGridPush(benchmark::State& state) {
  const BeamGeometry beams;
  const auto pts = scan({0.3, -0.2, 0.4}, beams);
  refmap::slam::TsdGrid grid;
  for (auto _ : state) {
    grid.push(pts, {0.3, -0.2, 0.4}, beams.angle_increment);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_TsdGridPush)->Unit(benchmark::kMicrosecond);

// The wide search of a failed registration (slam2d.wide_search_*), per use: the robot stood at
// the origin for 3 scans, then one scan 1.5 m / 60 deg away with the prediction stale. Timed:
// that scan's TsdSlam2d::process (local registration, wide correlative search at 2 m / 90 deg,
// model raycast at its pose, ICP); the counters `wide_med_us` / `wide_max_us` are its
// registration part alone (the push is not included).
void BM_TsdSlam2dWideSearch(benchmark::State& state) {
  const BeamGeometry beams;
  const auto still = scan({}, beams);
  const Pose2 jumped{0.9, -1.2, 1.0472};
  const auto away = scan(jumped, beams);
  std::vector<double> wide;
  double relocalised = 0.0, runs = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    refmap::slam::TsdSlam2d slam(refmap::slam::TsdSlam2dOptions{}, beams);
    for (int k = 0; k < 3; ++k) slam.process(still);
    state.ResumeTiming();
    const auto r = slam.process(away);
    benchmark::DoNotOptimize(r);
    wide.push_back(static_cast<double>(r.registration_us));
    relocalised += r.relocalised && r.accepted ? 1.0 : 0.0;
    runs += 1.0;
  }
  state.counters["wide_med_us"] = percentile(wide, 0.5);
  state.counters["wide_max_us"] = percentile(wide, 1.0);
  state.counters["relocalised"] = runs > 0.0 ? relocalised / runs : 0.0;
}
BENCHMARK(BM_TsdSlam2dWideSearch)->Unit(benchmark::kMillisecond)->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
