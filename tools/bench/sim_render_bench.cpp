// Rendering cost of the simulator: one full 1081-step, 3-echo scan of each bundled scene.
// Counters: scans/s and rays/s (beams; mirror bounces, glass crossings and footprint rays are
// extra work inside a beam).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "tools/sim/raytracer.hpp"

namespace {

using refmap::sim::RenderedScan;
using refmap::sim::Simulator;

// The bundled scenes, found from the source tree (CMake passes absolute source paths).
std::filesystem::path scene_dir() {
#ifdef REFMAP_SOURCE_DIR
  return std::filesystem::path(REFMAP_SOURCE_DIR) / "config" / "scenes";
#else
  return std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "config" / "scenes";
#endif
}

void render_scene(benchmark::State& state, const std::string& name) {
  const Simulator sim(refmap::sim::load_scene(scene_dir() / name));
  const double period = sim.scene().scanner.scan_period_s;
  const double duration = sim.trajectory_duration();
  RenderedScan scan;
  long k = 0;
  for (auto _ : state) {
    // Walk the trajectory so every part of the scene is measured.
    const double t = static_cast<double>(k++) * period;
    sim.render_scan(duration > 0.0 ? t - duration * static_cast<long>(t / duration) : t, scan);
    benchmark::DoNotOptimize(scan.beams.data());
    benchmark::ClobberMemory();
  }
  const auto scans = static_cast<double>(state.iterations());
  state.counters["scans/s"] = benchmark::Counter(scans, benchmark::Counter::kIsRate);
  state.counters["rays/s"] = benchmark::Counter(scans * static_cast<double>(scan.beams.size()),
                                                benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(render_scene, office_mirror, std::string("office-mirror.yaml"));
BENCHMARK_CAPTURE(render_scene, corridor_glass, std::string("corridor-glass.yaml"));
BENCHMARK_CAPTURE(render_scene, drive_by, std::string("drive-by.yaml"));

}  // namespace

BENCHMARK_MAIN();
