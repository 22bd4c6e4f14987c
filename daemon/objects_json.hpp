// The Post-Filter's objects as JSON: GET /api/v1/objects, WebSocket "objects" frames and the
// objects.json of a run's output directory (docs/api.md).
#pragma once

#include <cstddef>

#include <nlohmann/json.hpp>

#include "pipeline/postfilter/postfilter_stage.hpp"

namespace refmap::daemon {

// {"version", "runs", "trigger", "history": {scans, bytes}, "objects": [...],
//  "backprojected_points": [[x, y], ...] (at most max_points, evenly subsampled)}.
nlohmann::json objects_to_json(const pipeline::postfilter::ObjectsSnapshot& snapshot,
                               std::size_t max_points);

}  // namespace refmap::daemon
