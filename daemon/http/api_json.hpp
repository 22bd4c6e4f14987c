// The JSON documents of the API (docs/api.md), built from pipeline types. Pure.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "daemon/live_feed.hpp"
#include "pipeline/trajectory_log.hpp"

namespace refmap::daemon::http {

// {"error": code, "reason": reason}
std::string error_body(std::string_view code, std::string_view reason);

// Serialised without throwing on invalid UTF-8 (replaced by U+FFFD).
std::string dump(const nlohmann::json& j);

// {"sequence","time","x","y","yaw","accepted"}; time = host_time_ns / 1e9 (s).
nlohmann::json pose_json(const pipeline::TrajectoryEntry& entry);

// {"poses": [entries since..size()), "next": size()}: poll again with ?since=<next>.
nlohmann::json trajectory_json(const pipeline::TrajectoryLog& log, std::size_t since);

// GET /api/v1/scan: sequence, time, sensor_time_ms, pose, accepted, angle_min, angle_increment,
// beam_count, points [[x, y, intensity, label]] (mapping then affected points; sensor frame, m
// rounded to mm), objects [{"a": [x, y], "b": [x, y]}] (sensor frame).
nlohmann::json scan_json(const LiveScanFrame& frame);

}  // namespace refmap::daemon::http
