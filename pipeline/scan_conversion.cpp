#include "pipeline/scan_conversion.hpp"

#include <algorithm>
#include <numbers>

namespace refmap::pipeline {

void to_laser_scan(const scip::Scan& scan, const SensorGeometry& g, std::uint64_t sequence,
                   std::int64_t host_time_ns, std::uint64_t sensor_time_ms, LaserScan& out) {
  const double step_angle = 2.0 * std::numbers::pi / g.angular_resolution;
  const int cluster = scan.cluster();
  const double centre = scan.first_step() + 0.5 * (cluster - 1);
  out.sequence = sequence;
  out.host_time_ns = host_time_ns;
  out.sensor_time_ms = sensor_time_ms;
  out.beam_time_increment_s = g.scan_period_s / g.angular_resolution * cluster;
  out.angle_min_rad = static_cast<float>((centre - g.front_step) * step_angle);
  out.angle_increment_rad = static_cast<float>(cluster * step_angle);
  out.beam_count = std::min<int>(static_cast<int>(scan.steps.size()), kMaxBeams);
  for (int b = 0; b < out.beam_count; ++b) {
    const scip::StepEchoes& step = scan.steps[static_cast<std::size_t>(b)];
    auto& echoes = out.echoes[static_cast<std::size_t>(b)];
    int n = 0;
    for (int e = 0; e < step.count && n < kMaxEchoesPerBeam; ++e) {
      const scip::Echo& echo = step.echo[static_cast<std::size_t>(e)];
      if (echo.is_error(g.dmin_mm)) continue;
      echoes[static_cast<std::size_t>(n++)] = {static_cast<float>(echo.range_mm) * 1e-3f,
                                               static_cast<float>(echo.intensity)};
    }
    out.echo_count[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(n);
  }
}

}  // namespace refmap::pipeline
