// What a batch run leaves in its output directory (docs/refmapd.md): map.pgm + map.yaml
// (map_server), trajectory.json and trajectory.tum (the same poses for evo), run.json (counters
// and latencies).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "daemon/output_files.hpp"
#include "pipeline/pipeline2d.hpp"

namespace refmap::daemon {

nlohmann::json trajectory_to_json(const std::vector<pipeline::TrajectoryEntry>& trajectory);
nlohmann::json latency_to_json(const pipeline::LatencySummary& s);
nlohmann::json stats_to_json(const pipeline::PipelineStats& stats);
// {bytes, peak_bytes, tiles, refused_cells, extent_m: [x_min, y_min, x_max, y_max] or null}
nlohmann::json map_size_to_json(const pipeline::MapSizeStats& map);

// Stages map.pgm + map.yaml, trajectory.json, trajectory.tum and run.json in `out` (committed by
// the caller with the other outputs, all or none). False on the first failure; out.error() names
// the file.
bool add_run_outputs(OutputSet& out, const pipeline::Pipeline2d& pipeline, const nlohmann::json& run_info);

// An upper bound of the space the outputs take, checked at start (check_output_directory).
std::uint64_t output_bytes_bound(const slam::TsdGridOptions& grid, bool three_d);

}  // namespace refmap::daemon
