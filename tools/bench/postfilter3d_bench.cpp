// The 3D Post-Filter over the sweep history of the bundled 3D scenes (room-mirror-3d: 5 sweeps,
// two mirrors; stairway-glass-3d: 5 sweeps, two glass doors), rendered by the simulator and
// pre-filtered once in the set-up (tests/pipeline/postfilter3d/scene_pipeline.hpp): the storage
// chain (all sweeps into a fresh history), a run over the history, and the map update on a map
// built as the 3D stage builds it. Counters: the history's memory, objects, and the phantom
// voxels of a map of every echo, of the stage's map before the update and after it.
#include <benchmark/benchmark.h>

#include "tests/pipeline/postfilter3d/scene_pipeline.hpp"

namespace {

using namespace refmap;
using namespace refmap::pipeline::postfilter3d;
namespace scenes = refmap::pipeline::postfilter3d::testing;  // refmap::testing is another

const char* scene_name(int i) { return i == 0 ? "room-mirror-3d" : "stairway-glass-3d"; }

const scenes::Prefiltered& prefiltered(int i) {
  static const scenes::Prefiltered room = scenes::prefilter(scenes::render_scene_sweeps(scene_name(0)));
  static const scenes::Prefiltered stairs = scenes::prefilter(scenes::render_scene_sweeps(scene_name(1)));
  return i == 0 ? room : stairs;
}

SweepHistory3d history_of(const scenes::Prefiltered& p) {
  SweepHistory3d h;
  for (std::size_t i = 0; i < p.rendered.sweeps.size(); ++i) h.add(p.rendered.sweeps[i], p.pre[i], p.origins[i]);
  return h;
}

void BM_History3dAdd(benchmark::State& state) {
  const scenes::Prefiltered& p = prefiltered(static_cast<int>(state.range(0)));
  std::size_t bytes = 0, points = 0;
  for (auto _ : state) {
    SweepHistory3d h = history_of(p);
    bytes = h.memory().total_bytes();
    points = h.memory().points;
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["sweeps"] = static_cast<double>(p.rendered.sweeps.size());
  state.counters["history_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["kept_points"] = static_cast<double>(points);
}

void BM_PostFilter3dRun(benchmark::State& state) {
  const scenes::Prefiltered& p = prefiltered(static_cast<int>(state.range(0)));
  const SweepHistory3d h = history_of(p);
  PostFilter3d post;
  std::size_t objects = 0;
  for (auto _ : state) {
    const auto out = post.run(h);
    objects = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["objects"] = static_cast<double>(objects);
  state.counters["behind_points"] = static_cast<double>(post.last_run().behind_points);
  state.counters["valid_cells"] = static_cast<double>(post.last_run().valid_cells);
}

void BM_MapUpdate3d(benchmark::State& state) {
  const int scene = static_cast<int>(state.range(0));
  MapUpdate3dStats u;
  for (auto _ : state) {
    state.PauseTiming();
    scenes::ScenePipeline r = scenes::run_pipeline(scenes::render_scene_sweeps(scene_name(scene)), {}, true);
    // run_pipeline applied the update once already; time it again on a fresh map.
    slam3d::OccupancyMap3d map;
    for (std::size_t i = 0; i < r.rendered.sweeps.size(); ++i) {
      const auto& s = r.rendered.sweeps[i];
      std::vector<Eigen::Vector3f> mapping;
      const std::size_t slots = static_cast<std::size_t>(s.lines) * static_cast<std::size_t>(s.beams) * pipeline::kMaxEchoesPerBeam;
      for (std::size_t k = 0; k < slots; ++k) {
        const auto l = r.pre[i].labels[k];
        if (s.points[k].range > 0.0f && l != pipeline::EchoLabel::kInvalid && l != pipeline::EchoLabel::kAffected)
          mapping.emplace_back(s.points[k].x, s.points[k].y, s.points[k].z);
      }
      map.insert_sweep(mapping, s.origin);
    }
    state.counters["phantom_pct_every_echo"] = 100.0 * r.naive.phantom_fraction;
    state.counters["phantom_pct_before"] = 100.0 * r.before.phantom_fraction;
    state.counters["phantom_pct_after"] = 100.0 * r.after.phantom_fraction;
    state.counters["behind_glass_kept_before"] = r.before.behind_glass_kept;
    state.counters["behind_glass_kept_after"] = r.after.behind_glass_kept;
    state.counters["map_MB"] = static_cast<double>(map.memory_bytes()) / 1e6;
    state.ResumeTiming();
    u = apply_map_update(r.objects, r.history, map, {});
    benchmark::DoNotOptimize(u.cleared_voxels);
  }
  state.counters["cleared"] = static_cast<double>(u.cleared_voxels);
  state.counters["reflected"] = static_cast<double>(u.reflected_points);
  state.counters["glass_points"] = static_cast<double>(u.glass_points);
}

BENCHMARK(BM_History3dAdd)->ArgName("scene")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_PostFilter3dRun)->ArgName("scene")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_MapUpdate3d)->ArgName("scene")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
