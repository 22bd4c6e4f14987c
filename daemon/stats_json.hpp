// JSON of the rig's counters, shared by /api/v1/status and run.json (docs/refmapd.md).
#pragma once

#include <nlohmann/json.hpp>

#include "drivers/motor/motor.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"

namespace refmap::daemon {

// The motor's state and counters ("state", "readings", "timeouts", ..., "angle_rad").
nlohmann::json motor_health_json(const motor::MotorHealth& h);

// The 3D stages' latencies: {"assembly", "prefilter", "insertion", "postfilter"}.
nlohmann::json latency3d_json(const pipeline::Pipeline3dStats& st);

}  // namespace refmap::daemon
