// What a batch run leaves in its output directory (docs/refmapd.md): map.pgm + map.yaml
// (map_server), trajectory.json, run.json (counters and latencies).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline2d.hpp"

namespace refmap::daemon {

nlohmann::json trajectory_to_json(const std::vector<pipeline::TrajectoryEntry>& trajectory);
nlohmann::json latency_to_json(const pipeline::LatencySummary& s);
nlohmann::json stats_to_json(const pipeline::PipelineStats& stats);
// {bytes, peak_bytes, tiles, refused_cells, extent_m: [x_min, y_min, x_max, y_max] or null}
nlohmann::json map_size_to_json(const pipeline::MapSizeStats& map);

// Writes every output file; returns the first error as a message (empty on success).
std::string write_run_outputs(const std::filesystem::path& dir, const pipeline::Pipeline2d& pipeline,
                              const nlohmann::json& run_info);

}  // namespace refmap::daemon
