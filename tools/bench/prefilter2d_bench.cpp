// 2D Pre-Filter (issue 4, Algorithm 9) per-scan cost: 1081 beams, a mirror (two echoes on its
// beams) in a room, 5 mm range noise. Target: well under 0.5 ms median per scan on one core,
// no allocation per scan once warm. Reports median and p99 per scan (us) as counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <vector>

#include "pipeline/prefilter2d.hpp"
#include "tests/support/synthetic_scan.hpp"
// gcc 12 reports a false -Wmismatched-new-delete where the replaced operator delete is inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include "tools/bench/allocation_counter.hpp"
#pragma GCC diagnostic pop

namespace {

using namespace refmap::pipeline;

// This thread's CPU time (us): on a shared machine the wall-clock tail is mostly preemption.
double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

double percentile(std::vector<double>& values, int percent) {
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1,
                         values.size() * static_cast<std::size_t>(percent) / 100)];
}

// `every_beam_two_echoes`: the worst case, a second echo 0.5 m behind every first echo, so all
// 1081 first echoes are surface points and RANSAC runs on all of them.
std::vector<LaserScan> scans(int count, bool every_beam_two_echoes) {
  testing::World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  world.mirror({2.0f, -0.6f}, {2.0f, 0.6f});
  world.wall({1.0f, 2.0f}, {3.0f, 2.5f});
  std::vector<LaserScan> out;
  SplitMix64 noise(1234);
  for (int s = 0; s < count; ++s) {
    LaserScan scan = testing::render(world, static_cast<std::uint64_t>(s));
    for (int b = 0; b < scan.beam_count; ++b) {
      const auto beam = static_cast<std::size_t>(b);
      if (every_beam_two_echoes && scan.echo_count[beam] == 1) {
        scan.echoes[beam][1] = {scan.echoes[beam][0].range_m + 0.5f, 1000.0f};
        scan.echo_count[beam] = 2;
      }
      for (int e = 0; e < scan.echo_count[beam]; ++e) {
        const float u = static_cast<float>(noise.below(1u << 16)) / 65536.0f - 0.5f;
        scan.echoes[beam][static_cast<std::size_t>(e)].range_m += 0.01f * u;
      }
    }
    out.push_back(scan);
  }
  return out;
}

void run(benchmark::State& state, bool every_beam_two_echoes) {
  const std::vector<LaserScan> input = scans(64, every_beam_two_echoes);
  auto filter = std::make_unique<Prefilter2D>(PrefilterOptions{});
  auto out = std::make_unique<MaskedScan>();
  filter->filter(input[0], *out);  // warm up
  std::vector<double> wall_us, cpu_us;
  wall_us.reserve(1 << 20);
  cpu_us.reserve(1 << 20);
  std::size_t i = 0, objects = 0;
  const std::size_t allocations_before = refmap::bench::g_allocations.load();
  for (auto _ : state) {
    const double cpu_start = thread_cpu_us();
    const auto start = std::chrono::steady_clock::now();
    filter->filter(input[i++ % input.size()], *out);
    const auto stop = std::chrono::steady_clock::now();
    const double cpu_stop = thread_cpu_us();
    benchmark::DoNotOptimize(out->point_count);
    objects += static_cast<std::size_t>(out->object_count);
    if (wall_us.size() < wall_us.capacity()) {
      wall_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
      cpu_us.push_back(cpu_stop - cpu_start);
    }
  }
  const std::size_t allocations = refmap::bench::g_allocations.load() - allocations_before;
  state.counters["median_us"] = percentile(wall_us, 50);
  state.counters["p99_us"] = percentile(wall_us, 99);
  state.counters["cpu_median_us"] = percentile(cpu_us, 50);
  state.counters["cpu_p99_us"] = percentile(cpu_us, 99);
  state.counters["objects_per_scan"] = static_cast<double>(objects) / static_cast<double>(i);
  state.counters["allocs_per_scan"] = static_cast<double>(allocations) / static_cast<double>(i);
}

void BM_Prefilter2D_MirrorRoom(benchmark::State& state) { run(state, false); }
void BM_Prefilter2D_EveryBeamTwoEchoes(benchmark::State& state) { run(state, true); }

BENCHMARK(BM_Prefilter2D_MirrorRoom)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Prefilter2D_EveryBeamTwoEchoes)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
