// Real SLAM states for the persistence tests: the bundled office-mirror scene rendered by
// refmap-sim's ray tracer, fed scan by scan through a real Pipeline2d (Backpressure: every scan
// processed in order, so runs are deterministic).
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "pipeline/pipeline2d.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"
#include "tests/support/scene_scans.hpp"

namespace refmap::persistence::testing {

using refmap::test_support::office_scans;

// Scans [from, to) with the times a 40 Hz scanner gives them.
inline void feed(pipeline::Pipeline2d& pipe, const std::vector<scip::Scan>& scans, std::size_t from,
                 std::size_t to) {
  for (std::size_t k = from; k < to; ++k) {
    pipe.on_scan(scip::TimedScan{scans[k], static_cast<std::int64_t>(k) * 25'000'000,
                                 static_cast<std::uint64_t>(k) * 25, scans[k].timestamp_ms});
  }
}

// Records what SLAM did with every scan (called on the SLAM thread; read after finish()).
class ResultLog : public pipeline::ScanObserver {
 public:
  void on_scan(const pipeline::MaskedScan&, const slam::ScanResult& result) override {
    results.push_back(result);
  }
  std::vector<slam::ScanResult> results;
};

inline pipeline::Pipeline2dOptions replay_options() {
  pipeline::Pipeline2dOptions o;
  o.overload = pipeline::OverloadPolicy::Backpressure;
  return o;
}

// The state after scans [0, count) of the scene.
inline std::shared_ptr<const pipeline::SlamState> office_state(const std::vector<scip::Scan>& scans,
                                                               std::size_t count) {
  pipeline::Pipeline2d pipe(replay_options());
  feed(pipe, scans, 0, count);
  pipe.finish();
  return pipe.final_state();
}

}  // namespace refmap::persistence::testing
