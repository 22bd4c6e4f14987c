// A capture of a bundled scene for the 2D benchmarks: every scan of the scene's trajectory
// rendered by refmap-sim's ray tracer and encoded as the sensor sends it, once per process (the
// file stays in the temporary directory).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/reply_encoder.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"

namespace refmap::bench {

struct SceneCapture {
  std::filesystem::path file;
  double duration_s = 0;
};

// Renders every scan of the scene's trajectory into a capture, once per process.
inline SceneCapture capture_of(const std::string& scene_name) {
  const auto scene_file =
      std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes" / (scene_name + ".yaml");
  const auto file =
      std::filesystem::temp_directory_path() / ("refmap-bench-" + scene_name + ".refcap");
  sim::Simulator simulator(sim::load_scene(scene_file));
  SceneCapture capture{file, simulator.trajectory_duration()};
  if (std::filesystem::exists(file)) return capture;
  scip::CaptureWriter writer(file);
  const scip::MeasurementRequest request{};  // NE0000108001000
  const std::string echo = scip::echo_text(request);
  std::vector<scip::StepEchoes> steps(1081);
  sim::RenderedScan rendered;
  std::string bytes, scratch;
  writer.write_record(scip::RecordType::SessionStart, 0, {});
  for (std::uint32_t k = 0; k * 0.025 <= capture.duration_s; ++k) {
    simulator.render_scan(k * 0.025, rendered);
    sim::to_scip_steps(rendered, steps);
    bytes.clear();
    scip::append_scan_reply(bytes, echo, "99", k * 25, scip::traits(request.kind), steps, scratch);
    writer.write_record(scip::RecordType::SensorBytes, static_cast<std::int64_t>(k) * 25'000'000,
                        bytes);
  }
  writer.close();
  return capture;
}

inline double resident_mib() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      double kib = 0;
      status >> kib;
      return kib / 1024.0;
    }
  }
  return 0;
}

}  // namespace refmap::bench
