// Scans of a bundled scene rendered by refmap-sim's ray tracer (noise and all) and shaped as the
// SCIP driver delivers them: 1081 steps, 40 Hz sensor stamps. For tests that drive a real
// pipeline without a socket in between.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "drivers/scip/reply.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"

namespace refmap::test_support {

// The first `count` scans of the scene file `path`.
inline std::vector<scip::Scan> scene_file_scans(int count, const std::filesystem::path& path) {
  sim::Simulator simulator(sim::load_scene(path));
  std::vector<scip::Scan> scans(static_cast<std::size_t>(count));
  sim::RenderedScan rendered;
  for (int k = 0; k < count; ++k) {
    simulator.render_scan(k * 0.025, rendered);
    scip::Scan& scan = scans[static_cast<std::size_t>(k)];
    scan.echo = scip::MeasurementRequest{};
    scan.timestamp_ms = static_cast<std::uint32_t>(k * 25);
    scan.steps.resize(1081);
    sim::to_scip_steps(rendered, scan.steps);
  }
  return scans;
}

inline std::vector<scip::Scan> scene_scans(int count, const std::string& scene = "office-mirror") {
  return scene_file_scans(
      count, std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes" / (scene + ".yaml"));
}

// The first `count` scans of office-mirror.
inline std::vector<scip::Scan> office_scans(int count) { return scene_scans(count, "office-mirror"); }

}  // namespace refmap::test_support
