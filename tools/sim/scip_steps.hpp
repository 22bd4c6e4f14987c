// A rendered scan as the SCIP steps a sensor would send: a beam without echo reports its error
// code (spec: values below DMIN), otherwise its echoes nearest first.
#pragma once

#include <algorithm>
#include <span>

#include "drivers/scip/reply.hpp"
#include "tools/sim/raytracer.hpp"

namespace refmap::sim {

inline void to_scip_steps(const RenderedScan& scan, std::span<scip::StepEchoes> steps) {
  for (std::size_t i = 0; i < steps.size() && i < scan.beams.size(); ++i) {
    const RenderedBeam& beam = scan.beams[i];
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

}  // namespace refmap::sim
