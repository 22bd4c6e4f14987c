// The cost of the Post-Filter's map update (issue 15: "live is as good as lossless"). A bundled
// scene's capture (rendered by refmap-sim's ray tracer) is replayed lossless through the real
// Pipeline2d with the Post-Filter stage; its run at the end gives the scene's real object
// updates and the map they apply to (its history, its trajectory). Then:
// - Whole: apply_object_update() of every object on the map, as the SLAM thread did it before
//   (the time it held the SLAM thread), and the cells it changed;
// - Copy, Diff, Slice: the pieces of the live path: the grid copy the SLAM thread makes, the
//   diff on the Post-Filter's thread, and the SLAM thread's writing of the delta (ns per cell);
// - SlamStage: the SLAM stage's time per scan (p50 / p99 / max) in a replay where the
//   Post-Filter runs every 10 s of scans and its map updates go in while the scans flow, with
//   the updates applied whole on the SLAM thread (before) or computed aside and written in
//   slices (postfilter.update_cells_per_scan, after).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "drivers/scip/replay_source.hpp"
#include "pipeline/pipeline2d.hpp"
#include "pipeline/postfilter/map_updater.hpp"
#include "pipeline/postfilter/postfilter_stage.hpp"
#include "slam/map_delta.hpp"
#include "tools/bench/scene_capture.hpp"

namespace {

using namespace refmap;
namespace pf = pipeline::postfilter;

// The updates in the order the daemon applies them: glass, mirrors, glass again.
// With the history's evidence for the mirrors (MapUpdater's run_evidence(); its time goes to
// `evidence_ms`).
std::vector<std::shared_ptr<const pipeline::MapEdit::ObjectUpdate>> ordered_updates(
    const pf::ObjectsSnapshot& snap, const pf::PostFilter2d& filter,
    const pipeline::TrajectoryLog& log, double* evidence_ms = nullptr) {
  std::vector<std::shared_ptr<const pipeline::MapEdit::ObjectUpdate>> glass, mirrors, all;
  const auto start = std::chrono::steady_clock::now();
  const pf::RunEvidence evidence = pf::run_evidence(filter, snap.objects, {});
  for (const pf::ReflectiveObject& o : snap.objects) {
    if (o.kind == pf::ObjectKind::kUnknown) continue;
    (o.kind == pf::ObjectKind::kMirror ? mirrors : glass)
        .push_back(pf::object_update(o, filter, log, {}, &evidence));
  }
  if (evidence_ms != nullptr) {
    *evidence_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  all = glass;
  all.insert(all.end(), mirrors.begin(), mirrors.end());
  if (!mirrors.empty()) all.insert(all.end(), glass.begin(), glass.end());
  return all;
}

struct SceneUpdate {
  slam::TsdGrid map;  // the lossless map before any update
  std::vector<std::shared_ptr<const pipeline::MapEdit::ObjectUpdate>> updates;
  std::vector<slam::CellChange> changes;  // what the updates change on it
  double evidence_ms = 0.0;               // the history's evidence and the updates' sight lines
};

const SceneUpdate& scene_update(const std::string& scene) {
  static std::map<std::string, std::unique_ptr<SceneUpdate>> cache;
  auto& slot = cache[scene];
  if (slot) return *slot;
  slot = std::make_unique<SceneUpdate>();
  const bench::SceneCapture capture = bench::capture_of(scene);
  pipeline::Pipeline2dOptions options;
  options.overload = pipeline::OverloadPolicy::Backpressure;
  pipeline::Pipeline2d* pipe_ptr = nullptr;
  pf::PostFilterStageOptions pfo;
  pfo.lossless = true;
  pfo.loop_closure_trigger = false;
  SceneUpdate* out = slot.get();
  pf::PostFilterStage stage(pfo, [&](const pf::ObjectsSnapshot& snap,
                                     const pf::PostFilter2d& filter) {
    if (snap.trigger == "end")
      out->updates = ordered_updates(snap, filter, pipe_ptr->trajectory_log(), &out->evidence_ms);
  });
  pipeline::Pipeline2d pipe(options, &stage);
  pipe_ptr = &pipe;
  scip::ReplaySource source(capture.file, scip::ReplayOptions{}, pipe);
  source.run();
  pipe.finish();
  stage.finish(true);
  out->map = pipe.final_state()->grid;
  slam::TsdGrid edited = out->map;
  for (const auto& u : out->updates)
    slam::apply_object_update(edited, u->object, u->observations, u->options, u->evidence());
  out->changes = slam::diff(out->map, edited);
  return *out;
}

void BM_WholeUpdate(benchmark::State& state, const std::string& scene) {
  const SceneUpdate& s = scene_update(scene);
  for (auto _ : state) {
    state.PauseTiming();
    slam::TsdGrid grid = s.map;
    state.ResumeTiming();
    for (const auto& u : s.updates)
      slam::apply_object_update(grid, u->object, u->observations, u->options, u->evidence());
    benchmark::DoNotOptimize(grid);
  }
  state.counters["objects"] = static_cast<double>(s.updates.size());
  state.counters["cells_changed"] = static_cast<double>(s.changes.size());
  state.counters["evidence_ms"] = s.evidence_ms;
  state.counters["map_mib"] = static_cast<double>(s.map.memory_bytes()) / (1024.0 * 1024.0);
}

void BM_MapCopy(benchmark::State& state, const std::string& scene) {
  const SceneUpdate& s = scene_update(scene);
  for (auto _ : state) {
    auto copy = std::make_shared<slam::TsdGrid>(s.map);
    benchmark::DoNotOptimize(copy);
  }
  state.counters["map_mib"] = static_cast<double>(s.map.memory_bytes()) / (1024.0 * 1024.0);
}

void BM_Diff(benchmark::State& state, const std::string& scene) {
  const SceneUpdate& s = scene_update(scene);
  slam::TsdGrid edited = s.map;
  for (const auto& u : s.updates)
    slam::apply_object_update(edited, u->object, u->observations, u->options, u->evidence());
  for (auto _ : state) benchmark::DoNotOptimize(slam::diff(s.map, edited));
  state.counters["cells_changed"] = static_cast<double>(s.changes.size());
}

// The SLAM thread's share: writing the delta; reported per cell (the budget's unit).
void BM_Slice(benchmark::State& state, const std::string& scene) {
  const SceneUpdate& s = scene_update(scene);
  for (auto _ : state) {
    state.PauseTiming();
    slam::TsdGrid grid = s.map;
    state.ResumeTiming();
    benchmark::DoNotOptimize(slam::apply_slice(grid, s.changes, 0, s.changes.size()));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * s.changes.size()));
  state.counters["cells"] = static_cast<double>(s.changes.size());
}

// Before issue 15: the updates submitted whole while the pipeline runs, applied on the SLAM
// thread (the old MapUpdater, its order and its once-per-object rule).
class WholeUpdater {
 public:
  explicit WholeUpdater(pipeline::Pipeline2d*& pipe) : pipe_(pipe) {}
  void operator()(const pf::ObjectsSnapshot& snap, const pf::PostFilter2d& filter) {
    std::vector<const pf::ReflectiveObject*> fresh;
    for (const pf::ReflectiveObject& o : snap.objects) {
      if (o.kind == pf::ObjectKind::kUnknown) continue;
      const auto it = applied_.find(o.id);
      if (it == applied_.end() || it->second != o.kind) fresh.push_back(&o);
    }
    if (fresh.empty()) return;
    pf::ObjectsSnapshot only = snap;
    only.objects.clear();
    for (const auto* o : fresh) only.objects.push_back(*o);
    for (const auto& u : ordered_updates(only, filter, pipe_->trajectory_log())) {
      pipeline::MapEdit edit;
      edit.kind = pipeline::MapEdit::Kind::ApplyObject;
      edit.update = u;
      pipe_->submit_edit(edit);
    }
    for (const auto* o : fresh) applied_[o->id] = o->kind;
  }

 private:
  pipeline::Pipeline2d*& pipe_;
  std::map<std::uint32_t, pf::ObjectKind> applied_;
};

// Asks for a Post-Filter run every `every` scans (the SLAM thread; request_run is any-thread).
class PeriodicRun : public pipeline::ScanObserver {
 public:
  PeriodicRun(pf::PostFilterStage& stage, std::uint64_t every) : stage_(stage), every_(every) {}
  void on_scan(const pipeline::MaskedScan& scan, const slam::ScanResult& result) override {
    stage_.on_scan(scan, result);
    if (++scans_ % every_ == 0) stage_.request_run();
  }

 private:
  pf::PostFilterStage& stage_;
  std::uint64_t every_, scans_ = 0;
};

void BM_SlamStage(benchmark::State& state, const std::string& scene, bool sliced) {
  const bench::SceneCapture capture = bench::capture_of(scene);
  pipeline::PipelineStats stats;
  pf::MapUpdaterStats updater_stats;
  for (auto _ : state) {
    pipeline::Pipeline2dOptions options;
    options.overload = pipeline::OverloadPolicy::Backpressure;
    pipeline::Pipeline2d* pipe_ptr = nullptr;
    pf::MapUpdater live(pipe_ptr, {});
    WholeUpdater whole(pipe_ptr);
    pf::PostFilterStageOptions pfo;
    // Live, as refmapd runs it: the SLAM thread never waits for the Post-Filter (which waits for
    // the SLAM thread in copy_map()).
    pfo.lossless = false;
    pfo.loop_closure_trigger = false;
    pf::PostFilterStage stage(pfo,
                              [&](const pf::ObjectsSnapshot& snap, const pf::PostFilter2d& filter) {
                                if (snap.trigger == "end") return;  // the live updates only
                                if (sliced) {
                                  live(snap, filter);
                                } else {
                                  whole(snap, filter);
                                }
                              });
    PeriodicRun periodic(stage, 400);  // every 10 s of scans (40 Hz)
    pipeline::Pipeline2d pipe(options, &periodic);
    pipe_ptr = &pipe;
    // Paced at 4x (160 scans per second): the Post-Filter keeps up, the SLAM stage's time per
    // scan is its own work plus the updates.
    scip::ReplayOptions replay;
    replay.paced = true;
    replay.speed = 4.0;
    scip::ReplaySource source(capture.file, replay, pipe);
    const auto start = std::chrono::steady_clock::now();
    source.run();
    pipe.finish();
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    stage.finish(false);
    stats = pipe.stats();
    updater_stats = live.stats();
  }
  state.counters["scans"] = static_cast<double>(stats.slam.processed);
  state.counters["dropped"] = static_cast<double>(stats.dropped_total());
  state.counters["slam_p50_us"] = stats.slam.latency.median_us;
  state.counters["slam_p99_us"] = stats.slam.latency.p99_us;
  state.counters["slam_max_us"] = stats.slam.latency.max_us;
  state.counters["object_updates"] = static_cast<double>(stats.object_updates);
  state.counters["slices"] = static_cast<double>(stats.live_updates.slices);
  state.counters["slice_max_us"] = stats.live_updates.slice_latency.max_us;
  state.counters["cells_applied"] = static_cast<double>(stats.live_updates.cells_applied);
  state.counters["cells_conflicted"] = static_cast<double>(stats.live_updates.cells_conflicted);
  state.counters["recomputed"] = static_cast<double>(updater_stats.recomputed);
  state.counters["compute_ms"] = updater_stats.last_compute_ms;
}

#define SCENE_BENCHES(tag, name)                                                            \
  BENCHMARK_CAPTURE(BM_WholeUpdate, tag, std::string(name))->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_MapCopy, tag, std::string(name))->Unit(benchmark::kMicrosecond);     \
  BENCHMARK_CAPTURE(BM_Diff, tag, std::string(name))->Unit(benchmark::kMicrosecond);        \
  BENCHMARK_CAPTURE(BM_Slice, tag, std::string(name))->Unit(benchmark::kMicrosecond);       \
  BENCHMARK_CAPTURE(BM_SlamStage, tag##_whole, std::string(name), false)                    \
      ->UseManualTime()                                                                     \
      ->Iterations(1)                                                                       \
      ->Unit(benchmark::kMillisecond);                                                      \
  BENCHMARK_CAPTURE(BM_SlamStage, tag##_sliced, std::string(name), true)                    \
      ->UseManualTime()                                                                     \
      ->Iterations(1)                                                                       \
      ->Unit(benchmark::kMillisecond);

SCENE_BENCHES(corridor_glass, "corridor-glass")
SCENE_BENCHES(office_mirror, "office-mirror")
SCENE_BENCHES(hall_mirror, "hall-mirror")
SCENE_BENCHES(metal_lobby, "metal-lobby")

}  // namespace

BENCHMARK_MAIN();
