// Scans of a bundled scene rendered by refmap-sim's ray tracer, shaped as the driver delivers
// them, masked by the real Pre-Filter, with the TRUE pose of each scan from the scene's
// trajectory (taken at the middle of the scan, step AFRT): the Post-Filter's input without SLAM.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "drivers/scip/reply.hpp"
#include "pipeline/masked_scan.hpp"
#include "pipeline/prefilter2d.hpp"
#include "pipeline/scan_conversion.hpp"
#include "slam/pose2.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"

namespace refmap::pipeline::postfilter::testing {

inline std::filesystem::path scene_file(const char* name) {
  return std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes" / name;
}

class SceneHistory {
 public:
  explicit SceneHistory(sim::Scene scene, double rate_hz = 40.0)
      : simulator_(std::move(scene)), rate_hz_(rate_hz), prefilter_(PrefilterOptions{}) {
    scip_.steps.resize(static_cast<std::size_t>(simulator_.scene().scanner.step_count()));
    scip_.echo = scip::MeasurementRequest{};
  }

  // Scans over the whole trajectory (the last one starts before its end).
  int scan_count() const {
    return static_cast<int>(simulator_.trajectory_duration() * rate_hz_) + 1;
  }
  double duration_s() const { return simulator_.trajectory_duration(); }
  const sim::Scene& scene() const { return simulator_.scene(); }
  const sim::RenderedScan& rendered() const { return rendered_; }

  // Scan k (any order: the noise depends on the scan's time only).
  const MaskedScan& masked(int k, slam::Pose2& pose) {
    const double t = k / rate_hz_;
    simulator_.render_scan(t, rendered_);
    sim::to_scip_steps(rendered_, scip_.steps);
    scip_.timestamp_ms = static_cast<std::uint32_t>(t * 1000.0);
    to_laser_scan(scip_, SensorGeometry{}, static_cast<std::uint64_t>(k),
                  static_cast<std::int64_t>(t * 1e9), static_cast<std::uint64_t>(t * 1000.0),
                  laser_);
    prefilter_.filter(laser_, *masked_);
    const auto& scanner = simulator_.scene().scanner;
    const sim::Pose2 p = simulator_.pose_at(t + scanner.step_time(scanner.afrt));
    pose = slam::Pose2{p.x, p.y, p.yaw};
    return *masked_;
  }

 private:
  sim::Simulator simulator_;
  double rate_hz_;
  Prefilter2D prefilter_;
  sim::RenderedScan rendered_;
  scip::Scan scip_;
  LaserScan laser_;
  std::unique_ptr<MaskedScan> masked_ = std::make_unique<MaskedScan>();
};

}  // namespace refmap::pipeline::postfilter::testing
