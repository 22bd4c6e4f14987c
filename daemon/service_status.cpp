// What the server's and the watchdog's threads read of a running Service (ApiBackend): the
// status document, the objects, the map snapshots. Atomics and published snapshots only.
#include <sstream>
#include <string>

#include "daemon/http/api_json.hpp"
#include "daemon/objects_json.hpp"
#include "daemon/run_outputs.hpp"
#include "daemon/service.hpp"
#include "daemon/service_parts.hpp"
#include "daemon/stats_json.hpp"

namespace refmap::daemon {

namespace {

nlohmann::json counters_json(const SourceCounters& c, const pipeline::PipelineStats& s,
                             std::uint64_t live_feed_dropped, std::uint64_t reloads) {
  return {{"scans_received", c.scans},
          {"scans_in", s.scans_in},
          {"scans_processed", s.slam.processed},
          {"dropped", s.dropped_total()},
          {"check_errors", c.check_errors},
          {"parse_errors", c.parse_errors},
          {"resyncs", c.resyncs},
          {"skipped_blocks", c.skipped_blocks},
          {"reconnects", c.reconnects},
          {"stalls", c.stalls},
          {"connect_failures", c.connect_failures},
          {"handshake_failures", c.handshake_failures},
          {"sensor_dropped_scans", c.dropped_scans},
          {"rejected_scans", c.rejected_scans},
          {"error_status", c.error_status},
          {"bytes", c.bytes},
          {"rejected_registrations", s.rejected_registrations},
          {"relocalisations", s.relocalisations},
          {"wide_searches", s.wide_searches},
          {"track_lost", s.track_lost},
          {"live_feed_dropped", live_feed_dropped},
          {"map_edits", s.map_edits},
          {"map_resets", s.map_resets},
          {"reloads", reloads}};
}

// The live map updates (issue 15): what the SLAM stage applied of them and what the Post-Filter
// recomputed (docs/map-update.md, "Live map updates").
nlohmann::json live_updates_json(const pipeline::LiveUpdateStats& u,
                                 const pipeline::postfilter::MapUpdaterStats& m) {
  return {{"submitted", m.submitted},
          {"deltas", m.deltas},
          {"recomputed", m.recomputed},
          {"last_compute_ms", m.last_compute_ms},
          {"map_copies", u.map_copies},
          {"applied", u.updates_applied},
          {"conflicted", u.updates_conflicted},
          {"dropped", u.updates_dropped},
          {"cells_applied", u.cells_applied},
          {"cells_conflicted", u.cells_conflicted},
          {"cells_pending", u.cells_pending},
          {"slices", u.slices},
          {"surfaces_forced", u.surfaces_forced},
          {"slice_latency", latency_to_json(u.slice_latency)}};
}

// The 2D Post-Filter's counters, with its live map updates.
nlohmann::json postfilter_json(const ServiceParts& p, const pipeline::PipelineStats& s) {
  const auto ps = p.postfilter->stats();
  const auto snap = p.postfilter->objects();
  nlohmann::json j = {{"scans_stored", ps.scans_stored},
                      {"scans_dropped", ps.scans_dropped},
                      {"loop_closures", ps.loop_closures},
                      {"runs", ps.runs},
                      {"last_run_ms", ps.last_run_ms},
                      {"history_bytes", ps.history_bytes},
                      {"history_budget_bytes", ps.history_budget_bytes},
                      {"history_compactions", ps.history_compactions},
                      {"history_decimated_scans", ps.history_decimated_scans},
                      {"history_summarised_scans", ps.history_summarised_scans},
                      {"objects_version", snap->version}};
  if (p.updater) j["map_updates"] = live_updates_json(s.live_updates, p.updater->stats());
  return j;
}

// The 3D stage's counters and its last snapshot; asks for the next sweep's map-wide counts.
nlohmann::json map3d_json(pipeline::Pipeline3d& pipe3d) {
  const pipeline::Pipeline3dStats st = pipe3d.stats();
  nlohmann::json j = {{"scans_in", st.scans_in},
                      {"scans_dropped", st.scans_dropped},
                      {"sweeps", st.sweeps},
                      {"sweeps_dropped", st.sweeps_dropped},
                      {"scan_queue_depth", st.scan_queue_depth},
                      {"pending_scans", st.pending_scans},
                      {"scans_without_angle", st.scans_without_angle},
                      {"beams_without_angle", st.sweep_counters.beams_without_angle},
                      {"beams_without_pose", st.sweep_counters.beams_without_pose},
                      {"motor_readings", st.motor_readings},
                      {"motor_readings_dropped", st.motor_readings_dropped},
                      {"motor_sessions", st.motor_sessions},
                      {"horizontal_forwarded", st.horizontal_forwarded},
                      {"horizontal_mirrored", st.horizontal_mirrored},
                      {"pose_timeouts", st.pose_timeouts},
                      {"postfilter_runs", st.postfilter_runs},
                      {"loop_closures", st.loop_closures},
                      {"stop_runs", st.stop_runs},
                      {"sweeps_not_kept", st.sweeps_not_kept},
                      {"evidence_sweeps", st.evidence_sweeps},
                      {"known_mirror_echoes", st.known_mirror_echoes},
                      {"echoes",
                       {{"total", st.echoes},
                        {"valid", st.valid},
                        {"surface", st.surface},
                        {"affected", st.affected},
                        {"invalid", st.invalid},
                        {"out_of_range", st.out_of_range},
                        {"robot_body", st.robot_body},
                        {"outliers", st.outliers}}},
                      {"objects_found", st.objects},
                      {"latency", latency3d_json(st)}};
  // The map-wide counts are made on request: this read asks for the next sweep's.
  pipe3d.request_map_parts(pipeline::kMap3dOccupied);
  if (const auto snap = pipe3d.snapshot()) {
    j["version"] = snap->version;
    j["final"] = snap->final;
    j["occupied_voxels"] = snap->occupied_voxels();
    j["occupied_version"] = snap->occupied.version;  // the snapshot they were counted in
    j["cloud_points"] = snap->cloud.size();
    j["resolution"] = snap->resolution_m;
    j["memory_bytes"] = snap->memory_bytes;
    j["objects"] = snap->objects.size();
    j["encodings"] = {{"binary", st.binary_encodings}, {"occupied", st.occupied_encodings}};
  } else {
    j["version"] = 0;
  }
  return j;
}

// "rig" and, with the 3D stage, "motor" and "map3d".
void add_rig(nlohmann::json& j, const ServiceParts& p, const Config& cfg) {
  j["rig"] = {{"enabled", cfg.rig_enabled}};
  if (!p.pipe3d) return;
  const pipeline::Pipeline3dOptions& o = p.pipe3d->options();
  j["rig"]["angle_source"] = to_string(o.angle_source);
  j["rig"]["rpm"] =
      o.angle_source == pipeline::RigAngleSource::Motor ? cfg.motor.rpm : o.constant_rpm;
  if (p.motor) {
    j["motor"] = motor_health_json(p.motor->health());
    j["motor"]["device"] = p.motor_pty.empty() ? cfg.motor.device : p.motor_pty.string();
  }
  j["map3d"] = map3d_json(*p.pipe3d);
}

// The last pose of the 2D trajectory and the last 2D map snapshot (null before the first).
void add_pose_and_map(nlohmann::json& j, const pipeline::Pipeline2d& pipe) {
  const auto& log = pipe.trajectory_log();
  if (const std::size_t n = log.size(); n > 0) {
    const pipeline::TrajectoryEntry& e = log.at(n - 1);
    j["pose"] = {{"x", e.pose.x},
                 {"y", e.pose.y},
                 {"yaw", e.pose.yaw},
                 {"sequence", e.sequence},
                 {"accepted", e.accepted}};
  } else {
    j["pose"] = nullptr;
  }
  if (const auto snap = pipe.snapshot()) {
    j["map"] = {{"version", snap->version},
                {"scans", snap->scans},
                {"width", snap->grid.width},
                {"height", snap->grid.height},
                {"resolution", snap->grid.resolution}};
  } else {
    j["map"] = nullptr;
  }
}

// "checkpoint", "recording" and "watchdog", for those running.
void add_persistence(nlohmann::json& j, const ServiceParts& p, const Config& cfg) {
  if (const auto checkpointer = p.checkpointer.load()) {
    const persistence::CheckpointerStats cs = checkpointer->stats();
    j["checkpoint"] = {{"directory", cfg.state_dir},
                       {"written", cs.written},
                       {"failures", cs.failures},
                       {"skipped", cs.skipped},
                       {"timeouts", cs.timeouts},
                       {"last_bytes", cs.last_bytes},
                       {"last_duration_ms", cs.last_duration_ms},
                       {"last_unix_ns", cs.last_unix_ns},
                       {"last_scans", cs.last_scans},
                       {"last_error", cs.last_error}};
  }
  if (p.recorder) {
    const persistence::RecorderStats r = p.recorder->stats();
    j["recording"] = {{"current", r.current.string()},
                      {"files_started", r.files_started},
                      {"files_deleted", r.files_deleted},
                      {"bytes", r.bytes_written},
                      {"error", r.error}};
  }
  if (const auto watchdog = p.watchdog.load()) {
    j["watchdog"] = {{"pings", watchdog->pings()},
                     {"stalled", watchdog->stalled()},
                     {"stalls", watchdog->stalls()}};
  }
}

}  // namespace

std::string Service::status_line() const {
  const ServiceParts& p = *parts_;
  const auto cfg = published_.load();  // the watchdog's thread: the published configuration
  const auto s = p.pipe->stats();
  std::ostringstream out;
  out.precision(3);
  out << to_string(cfg->mode) << ' ' << p.source->input() << ": " << p.source->link() << ", "
      << scan_rate_hz_.load() << " scans/s, " << s.slam.processed << " processed, "
      << s.dropped_total() << " dropped";
  if (const auto snap = p.pipe->snapshot()) out << ", map v" << snap->version;
  return out.str();
}

nlohmann::json Service::status() const {
  const ServiceParts& p = *parts_;
  const auto cfg = published_.load();  // the server's thread: the published configuration
  const auto s = p.pipe->stats();
  const SourceCounters c = p.source->counters();
  nlohmann::json j = {
      {"mode", to_string(cfg->mode)},
      {"uptime_s", seconds_since(started_)},
      {"running", running_.load()},
      // --keep-serving: the pipelines finished, the final maps served
      {"finished", p.finished.load()},
      {"source",
       {{"input", p.source->input()},
        {"link", p.source->link()},
        {"ended", p.source_ended.load()},
        {"scan_rate_hz", scan_rate_hz_.load()}}},
      {"counters", counters_json(c, s, p.feed.dropped(), reloads_.load())},
      {"clock",
       {{"synchronised", c.time_synchronised},
        {"offset_ms", c.clock_offset_ms},
        {"drift_ppm", c.drift_ppm}}},
      {"queues", {{"prefilter", s.prefilter.queue_depth}, {"slam", s.slam.queue_depth}}},
      {"latency",
       {{"prefilter", latency_to_json(s.prefilter.latency)},
        {"slam", latency_to_json(s.slam.latency)},
        {"raycast", latency_to_json(s.raycast)},
        {"registration", latency_to_json(s.registration)},
        {"push", latency_to_json(s.push)}}},
      {"objects", p.postfilter ? p.postfilter->objects()->objects.size() : 0},
      {"map", map_size_to_json(s.map)},
  };
  if (p.postfilter) j["postfilter"] = postfilter_json(p, s);
  if (!p.scene.empty()) j["source"]["scene"] = p.scene;
  add_rig(j, p, *cfg);
  add_pose_and_map(j, *p.pipe);
  if (p.server) j["http"] = {{"port", p.server->port()}};
  add_persistence(j, p, *cfg);
  return j;
}

std::shared_ptr<const pipeline::MapSnapshot> Service::map() const {
  return parts_->pipe->snapshot();
}

nlohmann::json Service::objects_document(std::size_t max_points) const {
  nlohmann::json j;
  if (!parts_ || !parts_->postfilter) {
    j = {{"version", 0},
         {"objects", nlohmann::json::array()},
         {"backprojected_points", nlohmann::json::array()}};
  } else {
    j = objects_to_json(*parts_->postfilter->objects(), max_points);
  }
  if (parts_ && parts_->pipe3d) {
    const auto snap = parts_->pipe3d->snapshot();
    j["objects3d"] = snap ? http::objects3d_json(snap->objects) : nlohmann::json::array();
    j["objects3d_map_version"] = snap ? snap->version : 0;
  }
  j["version"] = objects_version();
  return j;
}

nlohmann::json Service::objects() const { return objects_document(2000); }

std::uint64_t Service::objects_version() const {
  if (!parts_) return 0;
  // Both grow monotonically, so their sum grows with every change of either.
  const std::uint64_t two = parts_->postfilter ? parts_->postfilter->objects()->version : 0;
  return two + parts_->objects3d_changes.load(std::memory_order_acquire);
}

bool Service::map3d_enabled() const { return published_.load()->rig_enabled; }

std::shared_ptr<const pipeline::Map3dSnapshot> Service::map3d() const {
  return parts_ && parts_->pipe3d ? parts_->pipe3d->snapshot() : nullptr;
}

void Service::request_map3d(unsigned parts) {
  if (parts_ && parts_->pipe3d) parts_->pipe3d->request_map_parts(parts);
}

}  // namespace refmap::daemon
