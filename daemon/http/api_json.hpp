// The JSON documents of the API (docs/api.md), built from pipeline types. Pure.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "daemon/live_feed.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "pipeline/trajectory_log.hpp"

namespace refmap::daemon::http {

// {"error": code, "reason": reason}
std::string error_body(std::string_view code, std::string_view reason);

// GET /api/v1/status's "build": {"commit", "build_type", "compiler"} of this binary (its
// "version" is build_version()).
nlohmann::json build_json();
std::string build_version();

// The value of `key` in a query string "a=1&b=2"; nullopt when absent.
std::optional<std::string_view> query_value(std::string_view query, std::string_view key);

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

// Issue 7. One classified 3D object: {"id", "kind", "confidence", "corners": [[x, y, z] x 4],
// "normal", "width_m", "height_m", "votes": {intensity_factor, backprojection, variation: {"vote",
// "value"}}, "sweeps_seen", "last_sweep"}; world frame, m (corners rounded to mm).
nlohmann::json object3d_json(const pipeline::Object3dInfo& object);
nlohmann::json objects3d_json(const std::vector<pipeline::Object3dInfo>& objects);

// The WebSocket "map3d" frame of a 3D snapshot: {"type": "map3d", "version", "sweeps",
// "sweep_index", "sweep_origin", "occupied_voxels", "cloud_points", "resolution",
// "postfilter_runs"}, plus "objects" (object3d_json each) when `with_objects`.
nlohmann::json map3d_frame_json(const pipeline::Map3dSnapshot& snapshot, bool with_objects);

// True when two snapshots' objects are the same (ids, kinds and corners).
bool same_objects3d(const std::vector<pipeline::Object3dInfo>& a, const std::vector<pipeline::Object3dInfo>& b);

}  // namespace refmap::daemon::http
