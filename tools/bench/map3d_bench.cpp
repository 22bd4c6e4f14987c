// The 3D map's sweep insertion (issue 7) on a rendered sweep: the first half turn of
// room-mirror-3d (120 scans, every echo a point, mirror phantoms included: an unfiltered sweep)
// and the constructed room of sweep3d_bench. Per insertion (arg 0 fast, 1 octomap, 2 coarse with
// its defaults, 3 coarse with 5 cm cells and the last 0.5 m exact):
// median per sweep into a map that already holds the room (steady state) and, separately, into an
// empty map; counters: the map's memory, and its agreement with OctoMap's own insertion
// (occupied and free voxel sets: shared / union, and voxels only one of them has).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <iterator>
#include <optional>
#include <tuple>
#include <vector>

#include "slam/map3d/occupancy_map3d.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/rig.hpp"
#include "tools/sim/world3d/scene3d.hpp"

namespace {

using refmap::slam3d::Map3dInsertion;
using refmap::slam3d::Map3dOptions;
using refmap::slam3d::OccupancyMap3d;

struct RenderedSweep {
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
};

const RenderedSweep& room_mirror_sweep() {
  static const RenderedSweep sweep = [] {
    RenderedSweep out;
    namespace sim3d = refmap::sim3d;
    const auto file = std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes/room-mirror-3d.yaml";
    const sim3d::Simulator3d sim(sim3d::load_scene3d(file));
    const sim3d::ConstantRateRig rig(sim.scene().rig);
    const auto& sc = sim.scene().scanner;
    const int scans = static_cast<int>(std::lround(30.0 / sim.scene().rig.rpm / sc.scan_period_s));  // a half turn
    sim3d::RenderedScan3 scan;
    for (int i = 0; i < scans; ++i) {
      const double t0 = i * sc.scan_period_s;
      sim.render_scan(t0, rig, scan);
      for (int s = scan.first_step; s <= scan.last_step; ++s) {
        const double t = t0 + s * sc.scan_period_s / sc.ares;
        const sim3d::Ray3 ray = sim.beam_ray(t, rig.angle_at(t), s);
        const auto& beam = scan.at_step(s);
        for (int e = 0; e < beam.echo_count; ++e) {
          const double r = beam.echoes[static_cast<std::size_t>(e)].range_mm * 1e-3;
          out.points.emplace_back(static_cast<float>(ray.origin.x + r * ray.direction.x),
                                  static_cast<float>(ray.origin.y + r * ray.direction.y),
                                  static_cast<float>(ray.origin.z + r * ray.direction.z));
        }
        out.origin = {ray.origin.x, ray.origin.y, ray.origin.z};  // the rig's axis: one point here
      }
    }
    return out;
  }();
  return sweep;
}

// The constructed room of sweep3d_bench, cast directly: 6 x 5 x 3 m seen from its middle at
// 0.5 m, 120 scan planes 1.5 deg apart about the x axis, 1081 beams 0.25 deg apart in each.
const RenderedSweep& constructed_room_sweep() {
  static const RenderedSweep sweep = [] {
    RenderedSweep out;
    const Eigen::Vector3d lo(-3.0, -2.5, 0.0), hi(3.0, 2.5, 3.0), o(0.0, 0.0, 0.5);
    out.origin = o;
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    for (int plane = 0; plane < 120; ++plane)
      for (int b = 0; b < 1081; ++b) {
        const double phi = plane * 1.5 * kDeg, theta = (-135.0 + 0.25 * b) * kDeg;
        const Eigen::Vector3d d(std::cos(theta), std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi));
        double r = 1e9;
        for (int a = 0; a < 3; ++a)
          if (std::abs(d[a]) > 1e-12) r = std::min(r, ((d[a] > 0 ? hi[a] : lo[a]) - o[a]) / d[a]);
        out.points.push_back((o + r * d).cast<float>());
      }
    return out;
  }();
  return sweep;
}

const RenderedSweep& sweep_of(const benchmark::State& state) {
  return state.range(1) == 0 ? room_mirror_sweep() : constructed_room_sweep();
}

Map3dOptions options_of(const benchmark::State& state) {
  Map3dOptions o;
  o.insertion = state.range(0) == 0 ? Map3dInsertion::fast
                : state.range(0) == 1 ? Map3dInsertion::octomap
                                      : Map3dInsertion::coarse;
  if (state.range(0) == 3) {  // a finer coarse insertion: 5 cm cells, the last 0.5 m exact
    o.coarse_cell_voxels = 2;
    o.coarse_exact_m = 0.5;
  }
  return o;
}

using VoxelSet = std::vector<std::tuple<long, long, long>>;
VoxelSet voxel_set(const std::vector<Eigen::Vector3f>& centres, double res) {
  VoxelSet out;
  out.reserve(centres.size());
  for (const Eigen::Vector3f& c : centres)
    out.emplace_back(std::lround(c.x() / res - 0.5), std::lround(c.y() / res - 0.5), std::lround(c.z() / res - 0.5));
  std::sort(out.begin(), out.end());
  return out;
}

// Shared / union, and the counts only in a and only in b.
void agreement(benchmark::State& state, const char* name, const VoxelSet& a, const VoxelSet& b) {
  VoxelSet both, only_a, only_b;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only_a));
  std::set_difference(b.begin(), b.end(), a.begin(), a.end(), std::back_inserter(only_b));
  const double uni = static_cast<double>(both.size() + only_a.size() + only_b.size());
  state.counters[std::string(name) + "_agree"] = uni > 0 ? static_cast<double>(both.size()) / uni : 1.0;
  state.counters[std::string(name) + "_only_this"] = static_cast<double>(only_a.size());
  state.counters[std::string(name) + "_only_octomap"] = static_cast<double>(only_b.size());
}

void counters(benchmark::State& state, const OccupancyMap3d& map, const RenderedSweep& sweep) {
  state.counters["points"] = static_cast<double>(sweep.points.size());
  state.counters["map_MiB"] = static_cast<double>(map.memory_bytes()) / (1024.0 * 1024.0);
  state.counters["occupied"] = static_cast<double>(map.occupied_voxels());
  // The same single sweep both ways, into empty maps.
  Map3dOptions reference_options = options_of(state);
  reference_options.insertion = Map3dInsertion::octomap;
  OccupancyMap3d mine(options_of(state)), reference(reference_options);
  mine.insert_sweep(sweep.points, sweep.origin);
  reference.insert_sweep(sweep.points, sweep.origin);
  const double res = reference_options.resolution_m;
  agreement(state, "occ", voxel_set(mine.occupied_voxel_centres(), res), voxel_set(reference.occupied_voxel_centres(), res));
  agreement(state, "free", voxel_set(mine.free_voxel_centres(), res), voxel_set(reference.free_voxel_centres(), res));
}

// Args: insertion (0 fast, 1 octomap, 2 coarse, 3 finer coarse), sweep (0 room-mirror-3d, 1 constructed room).
void BM_InsertRenderedSweep(benchmark::State& state) {
  const RenderedSweep& sweep = sweep_of(state);
  OccupancyMap3d map(options_of(state));
  for (auto _ : state) map.insert_sweep(sweep.points, sweep.origin);
  counters(state, map, sweep);
}
BENCHMARK(BM_InsertRenderedSweep)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_InsertRenderedSweepIntoEmptyMap(benchmark::State& state) {
  const RenderedSweep& sweep = sweep_of(state);
  std::optional<OccupancyMap3d> map;
  for (auto _ : state) {
    state.PauseTiming();
    map.reset();
    map.emplace(options_of(state));
    state.ResumeTiming();
    map->insert_sweep(sweep.points, sweep.origin);
  }
  state.counters["map_MiB"] = static_cast<double>(map->memory_bytes()) / (1024.0 * 1024.0);
}
BENCHMARK(BM_InsertRenderedSweepIntoEmptyMap)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
