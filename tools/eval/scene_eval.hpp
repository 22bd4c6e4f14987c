// refmap-eval --truth TRUTH --run DIR: a run of refmapd against refmap-sim's ground truth.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "tools/eval/plot.hpp"
#include "tools/eval/truth_reader.hpp"

namespace refmap::eval {

// Reads DIR/trajectory.json and DIR/map.yaml (+ map.pgm), aligns the trajectory to the truth
// (poses paired by sensor stamp), and scores the map in the scene frame. Keys: ate_rmse_m,
// ate_max_m, poses_matched, phantom_fraction, occupied_cells, phantom_cells, coverage {mirror,
// glass, behind_glass, walls} (null where the scene has none), coverage_seen (the same over the
// parts the scanner saw; null without `seen_parts` in the truth). Throws std::runtime_error.
struct RunEvalOptions {
  bool list_unmapped_seen = false;  // add `unmapped_seen`: the seen parts no cell covers (debug)
};
// `artifacts`, when given, receives what the scores were computed from (refmap-eval --plot).
nlohmann::json evaluate_run(const Truth& truth, const std::string& run_dir,
                            const RunEvalOptions& options = {}, RunArtifacts* artifacts = nullptr);

}  // namespace refmap::eval
