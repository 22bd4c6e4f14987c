// The 3D path's assembly and map insertion per sweep (issue 7): a half turn at 10 rpm (120 scans
// of 1081 beams, about 130000 beams, 3 s of data) of a 6 x 5 x 3 m room seen from its middle,
// the rig read every 20 ms. The whole 3D path must keep up at 10 rpm (3 s per sweep) with 5x
// headroom on one core: these two parts' medians are what they take of that budget.
// Counters: points per sweep, the map's occupied voxels and memory after the run. The insertion
// runs both ways: fast (arg 0, the default) and OctoMap's own insertPointCloud (arg 1), which
// give the same map.
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "pipeline/sweep/sweep_assembler.hpp"
#include "slam/map3d/occupancy_map3d.hpp"

namespace {

using refmap::pipeline::LaserScan;
using namespace refmap::pipeline::sweep;

constexpr double kPi = std::numbers::pi;
constexpr double kRate = 10.0 * 2.0 * kPi / 60.0;  // 10 rpm
constexpr std::int64_t kMs = 1'000'000;
constexpr int kScansPerSweep = 120;

// Range from p along unit d to the inside of the box [-3, 3] x [-2.5, 2.5] x [0, 3].
double range_in_room(const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  const Eigen::Vector3d lo(-3.0, -2.5, 0.0), hi(3.0, 2.5, 3.0);
  double best = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    if (std::abs(d[axis]) < 1e-12) continue;
    const double wall = d[axis] > 0 ? hi[axis] : lo[axis];
    best = std::min(best, (wall - p[axis]) / d[axis]);
  }
  return best;
}

struct Recording {
  RigAngleTrack track{1024};
  std::vector<LaserScan> scans;
};

// One half turn rendered through the same frame chain the assembler inverts.
const Recording& half_turn() {
  static const Recording r = [] {
    Recording rec;
    for (std::int64_t t = 0; t <= 3200 * kMs; t += 20 * kMs) rec.track.add({t, kRate * static_cast<double>(t) * 1e-9});
    const RigTransform rig({});
    rec.scans.resize(kScansPerSweep);
    for (int i = 0; i < kScansPerSweep; ++i) {
      LaserScan& s = rec.scans[static_cast<std::size_t>(i)];
      s.host_time_ns = i * 25 * kMs + kMs;
      s.beam_count = 1081;
      s.angle_min_rad = static_cast<float>(-0.75 * kPi);
      s.angle_increment_rad = static_cast<float>(0.25 * kPi / 180.0);
      for (int b = 0; b < s.beam_count; ++b) {
        const double t = static_cast<double>(s.host_time_ns) * 1e-9 + b * s.beam_time_increment_s;
        const double angle = kRate * t;
        const Eigen::Vector3d o = rig.optical_centre({}, angle);
        const Eigen::Vector3d d = (rig.point({}, angle, s.beam_angle(b), 1.0) - o).normalized();
        s.echo_count[static_cast<std::size_t>(b)] = 1;
        s.echoes[static_cast<std::size_t>(b)][0] = {static_cast<float>(range_in_room(o, d)), 1000.0f};
      }
    }
    return rec;
  }();
  return r;
}

void BM_AssembleSweep(benchmark::State& state) {
  const Recording& rec = half_turn();
  const FixedPose still({0.0, 0.0, 0.0});
  std::size_t points = 0;
  SweepAssembler assembler({}, {}, [&](const Sweep& s) { points = s.valid_points; });
  for (auto _ : state) {
    for (const LaserScan& s : rec.scans) assembler.add(s, rec.track, still);
    assembler.flush();
  }
  state.counters["points"] = static_cast<double>(points);
  state.counters["beams"] = static_cast<double>(kScansPerSweep * 1081);
}
BENCHMARK(BM_AssembleSweep)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The assembled half turn as the map takes it: world-frame points and the sweep's origin.
struct AssembledSweep {
  std::vector<Eigen::Vector3f> cloud;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
};

const AssembledSweep& assembled_sweep() {
  static const AssembledSweep a = [] {
    AssembledSweep out;
    const Recording& rec = half_turn();
    const FixedPose still({0.0, 0.0, 0.0});
    SweepAssembler assembler({}, {}, [&](const Sweep& s) {
      out.cloud.clear();
      for (const SweepPoint& p : s.points)
        if (p.range > 0.0f) out.cloud.emplace_back(p.x, p.y, p.z);
      out.origin = s.origin;
    });
    for (const LaserScan& s : rec.scans) assembler.add(s, rec.track, still);
    assembler.flush();
    return out;
  }();
  return a;
}

refmap::slam3d::Map3dOptions insertion_options(const benchmark::State& state) {
  refmap::slam3d::Map3dOptions o;
  o.insertion = state.range(0) == 0 ? refmap::slam3d::Map3dInsertion::fast : refmap::slam3d::Map3dInsertion::octomap;
  return o;
}

void map_counters(benchmark::State& state, const refmap::slam3d::OccupancyMap3d& map, std::size_t points) {
  state.counters["points"] = static_cast<double>(points);
  state.counters["occupied_voxels"] = static_cast<double>(map.occupied_voxels());
  state.counters["map_MiB"] = static_cast<double>(map.memory_bytes()) / (1024.0 * 1024.0);
}

// Arg 0: the fast insertion (default), 1: OctoMap's insertPointCloud (the reference).
// The same room again and again: a standing robot, the steady state of a mapped place.
void BM_InsertSweepIntoOctoMap(benchmark::State& state) {
  const AssembledSweep& sweep = assembled_sweep();
  refmap::slam3d::OccupancyMap3d map(insertion_options(state));
  for (auto _ : state) map.insert_sweep(sweep.cloud, sweep.origin);
  map_counters(state, map, sweep.cloud.size());
}
BENCHMARK(BM_InsertSweepIntoOctoMap)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// The first sweep into an empty map: a place never seen, every node new.
void BM_InsertFirstSweepIntoOctoMap(benchmark::State& state) {
  const AssembledSweep& sweep = assembled_sweep();
  std::optional<refmap::slam3d::OccupancyMap3d> map;
  for (auto _ : state) {
    state.PauseTiming();
    map.reset();
    map.emplace(insertion_options(state));
    state.ResumeTiming();
    map->insert_sweep(sweep.cloud, sweep.origin);
  }
  map_counters(state, *map, sweep.cloud.size());
}
BENCHMARK(BM_InsertFirstSweepIntoOctoMap)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
