// The 3D Pre-Filter per sweep: a half turn at 10 rpm (120 lines x 1081 beams, ~130000 beams) of
// a constructed 5 x 4.4 x 2.4 m room with a 60 x 40 cm mirror (tests/pipeline/prefilter3d/
// constructed_sweep.hpp). Issue 7: the whole 3D path must keep up with 3 s per sweep with at least
// 5x headroom on one core, so the Pre-Filter's share must stay well below 600 ms.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "pipeline/prefilter3d/prefilter3d.hpp"
#include "tests/pipeline/prefilter3d/constructed_sweep.hpp"

namespace {

using namespace refmap;

const test3d::ConstructedSweep& sweep_of(int scene) {
  static const test3d::ConstructedSweep mirror = test3d::render(test3d::mirror_scene());
  static const test3d::ConstructedSweep room = test3d::render(test3d::room_scene());
  return scene == 0 ? mirror : room;
}

// Args {scene, range_aware}: scene 0 the room with a mirror, 1 the same room without;
// range_aware 1 the default outlier rule, 0 the thesis' fixed one (30 neighbours in 0.1 m).
// Per-step counters: the mean wall time per sweep of each step (Prefilter3dTimings), and the
// share of the echoes the outlier filter's k-d tree decided (the others settled by the window).
void BM_Prefilter3dSweep(benchmark::State& state) {
  const test3d::ConstructedSweep& s = sweep_of(static_cast<int>(state.range(0)));
  pipeline::prefilter3d::PreFilter3dOptions options;
  options.outlier_range_aware = state.range(1) != 0;
  pipeline::prefilter3d::Prefilter3d filter{options};
  pipeline::prefilter3d::Prefilter3dResult result;
  const pipeline::sweep::FixedPose robot(slam::Pose2{0.0, 0.0, 0.0});
  filter.filter(s.sweep, robot, result);  // first sweep sizes the buffers
  pipeline::prefilter3d::Prefilter3dTimings sum;
  double sweeps = 0.0;
  for (auto _ : state) {
    filter.filter(s.sweep, robot, result);
    benchmark::DoNotOptimize(result.labels.data());
    const auto& t = result.timings;
    sum.receive_ms += t.receive_ms;
    sum.box_ms += t.box_ms;
    sum.outliers_ms += t.outliers_ms;
    sum.reflections_ms += t.reflections_ms;
    sum.surface_outliers_ms += t.surface_outliers_ms;
    sum.clusters_ms += t.clusters_ms;
    sum.planes_ms += t.planes_ms;
    sum.remask_ms += t.remask_ms;
    sum.votes_ms += t.votes_ms;
    sweeps += 1.0;
  }
  const double n = std::max(sweeps, 1.0);
  state.counters["echoes"] = static_cast<double>(result.counters.echoes);
  state.counters["objects"] = static_cast<double>(result.objects.size());
  state.counters["beams"] = static_cast<double>(s.sweep.lines) * s.sweep.beams;
  state.counters["outliers"] = static_cast<double>(result.counters.outliers);
  state.counters["tree_share"] =
      static_cast<double>(result.counters.outlier_tree_queries) / std::max<double>(1.0, static_cast<double>(result.counters.echoes));
  state.counters["receive_ms"] = sum.receive_ms / n;
  state.counters["box_ms"] = sum.box_ms / n;
  state.counters["outliers_ms"] = sum.outliers_ms / n;
  state.counters["reflect_ms"] = sum.reflections_ms / n;
  state.counters["surf_outl_ms"] = sum.surface_outliers_ms / n;
  state.counters["clusters_ms"] = sum.clusters_ms / n;
  state.counters["planes_ms"] = sum.planes_ms / n;
  state.counters["remask_ms"] = sum.remask_ms / n;
  state.counters["votes_ms"] = sum.votes_ms / n;
}
BENCHMARK(BM_Prefilter3dSweep)
    ->ArgNames({"scene", "range_aware"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
