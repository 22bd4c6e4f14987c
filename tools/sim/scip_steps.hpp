// A rendered scan, 2D or 3D, as the SCIP steps a sensor would send: a beam without echo reports
// its error code (spec: values below DMIN), otherwise its echoes nearest first.
#pragma once

#include <algorithm>
#include <span>

#include "drivers/scip/reply.hpp"
#include "tools/sim/echo.hpp"

namespace refmap::sim {

template <class Point>
void to_scip_steps(std::span<const BasicRenderedBeam<Point>> beams,
                   std::span<scip::StepEchoes> steps) {
  for (std::size_t i = 0; i < steps.size() && i < beams.size(); ++i) {
    const BasicRenderedBeam<Point>& beam = beams[i];
    scip::StepEchoes& out = steps[i];
    if (beam.echo_count == 0) {
      out.count = 1;
      out.echo[0] = {beam.error, 0};
      continue;
    }
    out.count = std::min<std::uint8_t>(beam.echo_count, scip::kMaxEchoes);
    for (std::size_t e = 0; e < out.count; ++e) {
      out.echo[e] = {beam.echoes[e].range_mm, beam.echoes[e].intensity};
    }
  }
}

// Any rendered scan: sim::RenderedScan, sim3d::RenderedScan3.
template <class Point>
void to_scip_steps(const BasicRenderedScan<Point>& scan, std::span<scip::StepEchoes> steps) {
  to_scip_steps(std::span<const BasicRenderedBeam<Point>>(scan.beams), steps);
}

}  // namespace refmap::sim
