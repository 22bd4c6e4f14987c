// The 3D Pre-Filter per sweep: a half turn at 10 rpm (120 lines x 1081 beams, ~130000 beams) of
// a constructed 5 x 4.4 x 2.4 m room with a 60 x 40 cm mirror (tests/pipeline/prefilter3d/
// constructed_sweep.hpp). Issue 7: the whole 3D path must keep up with 3 s per sweep with at least
// 5x headroom on one core, so the Pre-Filter's share must stay well below 600 ms.
#include <benchmark/benchmark.h>

#include "pipeline/prefilter3d/prefilter3d.hpp"
#include "tests/pipeline/prefilter3d/constructed_sweep.hpp"

namespace {

using namespace refmap;

const test3d::ConstructedSweep& sweep_of(int scene) {
  static const test3d::ConstructedSweep mirror = test3d::render(test3d::mirror_scene());
  static const test3d::ConstructedSweep room = test3d::render(test3d::room_scene());
  return scene == 0 ? mirror : room;
}

void BM_Prefilter3dSweep(benchmark::State& state) {
  const test3d::ConstructedSweep& s = sweep_of(static_cast<int>(state.range(0)));
  pipeline::prefilter3d::Prefilter3d filter{pipeline::prefilter3d::PreFilter3dOptions{}};
  pipeline::prefilter3d::Prefilter3dResult result;
  const pipeline::sweep::FixedPose robot(slam::Pose2{0.0, 0.0, 0.0});
  filter.filter(s.sweep, robot, result);  // first sweep sizes the buffers
  for (auto _ : state) {
    filter.filter(s.sweep, robot, result);
    benchmark::DoNotOptimize(result.labels.data());
  }
  state.counters["echoes"] = static_cast<double>(result.counters.echoes);
  state.counters["objects"] = static_cast<double>(result.objects.size());
  state.counters["beams"] = static_cast<double>(s.sweep.lines) * s.sweep.beams;
}
BENCHMARK(BM_Prefilter3dSweep)
    ->ArgName("scene")  // 0: room with a mirror, 1: the same room without
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
