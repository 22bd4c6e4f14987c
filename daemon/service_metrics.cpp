// GET /metrics of a running Service (ApiBackend::metrics): the Prometheus text exposition of
// the source's, the pipelines', the persistence's and the rig's counters (docs/refmapd.md).
#include <array>
#include <initializer_list>
#include <sstream>
#include <string>
#include <utility>

#include "daemon/service.hpp"
#include "daemon/service_parts.hpp"

namespace refmap::daemon {

namespace {

// One sample of a metric without labels: its name, type ("counter" or "gauge"), help text and
// value.
struct Metric {
  const char* name;
  const char* type;
  const char* help;
  double value;
};

void prometheus(std::ostringstream& out, const Metric& m, const std::string& labels = {}) {
  out << "# HELP " << m.name << ' ' << m.help << "\n# TYPE " << m.name << ' ' << m.type << '\n'
      << m.name << labels << ' ' << m.value << '\n';
}

void prometheus(std::ostringstream& out, std::initializer_list<Metric> metrics) {
  for (const Metric& m : metrics) prometheus(out, m);
}

// A counter or gauge as Prometheus's samples are: a double.
template <typename T>
double to_double(T v) {
  return static_cast<double>(v);
}

// One gauge per edge of the explored extent; none while the map is empty.
void prometheus_map_extent(std::ostringstream& out, const pipeline::MapSizeStats& m) {
  if (m.empty) return;
  out << "# HELP refmap_map_extent_meters Explored extent of the 2D map (its allocated "
         "partitions).\n"
         "# TYPE refmap_map_extent_meters gauge\n";
  static constexpr std::array<const char*, 4> kEdges{"x_min", "y_min", "x_max", "y_max"};
  for (std::size_t i = 0; i < kEdges.size(); ++i) {
    out << "refmap_map_extent_meters{edge=\"" << kEdges[i] << "\"} " << m.extent_m[i] << '\n';
  }
}

using LatencyStages =
    std::initializer_list<std::pair<const char*, const pipeline::LatencySummary*>>;

// A summary of latencies by stage: median, p99 and count (with_sum: and the sum) per stage.
void prometheus_latency(std::ostringstream& out, const std::string& name, const char* help,
                        LatencyStages stages, bool with_sum) {
  out << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " summary\n";
  for (const auto& [stage, l] : stages) {
    const std::string base = name + "{stage=\"" + stage + "\"";
    out << base << ",quantile=\"0.5\"} " << l->median_us * 1e-6 << '\n'
        << base << ",quantile=\"0.99\"} " << l->p99_us * 1e-6 << '\n';
    if (with_sum) {
      out << name << "_sum{stage=\"" << stage << "\"} "
          << l->mean_us * 1e-6 * static_cast<double>(l->count) << '\n';
    }
    out << name << "_count{stage=\"" << stage << "\"} " << l->count << '\n';
  }
}

void prometheus_live_updates(std::ostringstream& out, const pipeline::LiveUpdateStats& u,
                             const pipeline::postfilter::MapUpdaterStats& m) {
  prometheus(
      out,
      {{"refmap_postfilter_updates_submitted_total", "counter",
        "Object map updates handed to the SLAM stage.", to_double(m.submitted)},
       {"refmap_postfilter_updates_recomputed_total", "counter",
        "Object map updates recomputed (conflicted or dropped).", to_double(m.recomputed)},
       {"refmap_postfilter_updates_applied_total", "counter", "Live map updates (deltas) applied.",
        to_double(u.updates_applied)},
       {"refmap_postfilter_updates_conflicted_total", "counter",
        "Live map updates with a cell SLAM wrote since (recomputed).",
        to_double(u.updates_conflicted)},
       {"refmap_postfilter_updates_dropped_total", "counter",
        "Live map updates dropped: reset, relocalisation or lost track since.",
        to_double(u.updates_dropped)},
       {"refmap_postfilter_update_cells_applied_total", "counter",
        "Cells written by live map updates.", to_double(u.cells_applied)},
       {"refmap_postfilter_update_cells_conflicted_total", "counter",
        "Cells of live map updates left as SLAM wrote them since.", to_double(u.cells_conflicted)},
       {"refmap_postfilter_update_cells_pending", "gauge",
        "Cells of live map updates not yet applied.", to_double(u.cells_pending)}});
}

// The source's and the 2D SLAM's counters and the 2D map's size.
void prometheus_source_and_map(std::ostringstream& out, const SourceCounters& c,
                               const pipeline::PipelineStats& s) {
  prometheus(
      out,
      {{"refmap_scans_received_total", "counter", "Scans decoded by the driver.",
        to_double(c.scans)},
       {"refmap_scans_processed_total", "counter", "Scans through the SLAM stage.",
        to_double(s.slam.processed)},
       {"refmap_scans_dropped_total", "counter", "Scans dropped under overload.",
        to_double(s.dropped_total())},
       {"refmap_check_errors_total", "counter", "SCIP replies discarded for a bad check character.",
        to_double(c.check_errors)},
       {"refmap_parse_errors_total", "counter", "SCIP parse errors (any kind).",
        to_double(c.parse_errors)},
       {"refmap_reconnects_total", "counter", "Scanner connections after the first.",
        to_double(c.reconnects)},
       {"refmap_stalls_total", "counter", "Scanner streams that stalled.", to_double(c.stalls)},
       {"refmap_connect_failures_total", "counter", "Failed connection attempts.",
        to_double(c.connect_failures)},
       {"refmap_rejected_registrations_total", "counter", "Scans whose registration was rejected.",
        to_double(s.rejected_registrations)},
       {"refmap_map_bytes", "gauge", "Memory of the 2D map (tiles and tile table).",
        to_double(s.map.bytes)},
       {"refmap_map_tiles", "gauge", "Allocated partitions of the 2D map.", to_double(s.map.tiles)},
       {"refmap_map_refused_cells_total", "counter", "Cell updates the map memory cap refused.",
        to_double(s.map.refused_cells)}});
  prometheus_map_extent(out, s.map);
  prometheus(out, {{"refmap_relocalisations_total", "counter",
                    "Scans whose pose the wide search found after a failed registration.",
                    to_double(s.relocalisations)},
                   {"refmap_wide_searches_total", "counter",
                    "Wide searches run (local registration failed or ambiguous).",
                    to_double(s.wide_searches)},
                   {"refmap_track_lost", "gauge", "1 while the 2D SLAM has lost its track.",
                    s.track_lost ? 1.0 : 0.0}});
}

void prometheus_postfilter_history(std::ostringstream& out,
                                   const pipeline::postfilter::PostFilterStage& postfilter) {
  const auto ps = postfilter.stats();
  prometheus(
      out,
      {{"refmap_postfilter_history_bytes", "gauge", "Memory of the 2D Post-Filter's scan history.",
        to_double(ps.history_bytes)},
       {"refmap_postfilter_history_budget_bytes", "gauge",
        "postfilter.history_max_mb in bytes (0: unbounded).", to_double(ps.history_budget_bytes)},
       {"refmap_postfilter_history_compactions_total", "counter",
        "Compaction passes of the history over its budget.", to_double(ps.history_compactions)},
       {"refmap_postfilter_history_decimated_scans_total", "counter",
        "Halvings of a history scan's points by the budget.",
        to_double(ps.history_decimated_scans)},
       {"refmap_postfilter_history_summarised_scans_total", "counter",
        "History scans reduced to their summary by the budget.",
        to_double(ps.history_summarised_scans)}});
}

void prometheus_checkpoints(std::ostringstream& out, const persistence::CheckpointerStats& cs) {
  prometheus(out, {{"refmap_checkpoints_written_total", "counter", "Checkpoints written.",
                    to_double(cs.written)},
                   {"refmap_checkpoint_failures_total", "counter", "Checkpoint writes that failed.",
                    to_double(cs.failures)},
                   {"refmap_checkpoint_last_bytes", "gauge", "Size of the last checkpoint.",
                    to_double(cs.last_bytes)}});
}

void prometheus_motor(std::ostringstream& out, const motor::MotorHealth& h) {
  prometheus(out,
             {{"refmap_motor_running", "gauge", "1 while the rig motor turns (state Running).",
               h.state == motor::MotorState::Running ? 1.0 : 0.0},
              {"refmap_motor_readings_total", "counter", "Motor readings published.",
               to_double(h.readings)},
              {"refmap_motor_timeouts_total", "counter", "Motor requests without a reply in time.",
               to_double(h.timeouts)},
              {"refmap_motor_bad_crc_total", "counter", "Motor replies with a wrong CRC.",
               to_double(h.bad_crc)},
              {"refmap_motor_reconnects_total", "counter", "Motor links lost and reopened.",
               to_double(h.reconnects)},
              {"refmap_motor_stalls_total", "counter", "Rig stall episodes.", to_double(h.stalls)},
              {"refmap_motor_alerts_total", "counter", "Motor replies with the alert bit.",
               to_double(h.alerts)},
              {"refmap_motor_temperature_celsius", "gauge",
               "Last motor temperature read (-1: none yet).", to_double(h.temperature_c)}});
}

// The 3D stage's counters and latencies; asks for the map-wide counts of the next scrape.
void prometheus_3d(std::ostringstream& out, pipeline::Pipeline3d& pipe3d) {
  const pipeline::Pipeline3dStats st = pipe3d.stats();
  prometheus(out, {{"refmap_3d_scans_total", "counter", "Scans into the 3D stage.",
                    to_double(st.scans_in)},
                   {"refmap_3d_scans_dropped_total", "counter",
                    "Scans the 3D stage dropped under overload.", to_double(st.scans_dropped)},
                   {"refmap_3d_sweeps_total", "counter",
                    "Sweeps filtered and inserted into the 3D map.", to_double(st.sweeps)},
                   {"refmap_3d_sweeps_dropped_total", "counter",
                    "Sweeps dropped in front of the map thread.", to_double(st.sweeps_dropped)}});
  pipe3d.request_map_parts(pipeline::kMap3dOccupied);  // the counts, for the next scrape
  if (const auto snap = pipe3d.snapshot()) {
    prometheus(out, {{"refmap_3d_map_version", "gauge", "3D map snapshots published.",
                      to_double(snap->version)},
                     {"refmap_3d_occupied_voxels", "gauge",
                      "Occupied voxels of the 3D map (as of the snapshot they were counted in).",
                      to_double(snap->occupied_voxels())},
                     {"refmap_3d_map_memory_bytes", "gauge", "Memory of the OctoMap.",
                      to_double(snap->memory_bytes)}});
  }
  prometheus_latency(
      out, "refmap_3d_stage_latency_seconds",
      "Per-scan (assembly) or per-sweep latency of the 3D stages.",
      {{"assembly", &st.assembly}, {"prefilter", &st.prefilter}, {"insertion", &st.insertion}},
      /*with_sum=*/false);
}

}  // namespace

std::string Service::metrics() const {
  const ServiceParts& p = *parts_;
  const auto s = p.pipe->stats();
  const SourceCounters c = p.source->counters();
  std::ostringstream out;
  out.precision(9);
  prometheus(out, {{"refmap_uptime_seconds", "gauge", "Seconds since refmapd started.",
                    seconds_since(started_)},
                   {"refmap_link_up", "gauge", "1 while the scanner streams or the replay runs.",
                    p.source->link() == "streaming" || p.source->link() == "replaying" ? 1.0 : 0.0},
                   {"refmap_scan_rate_hz", "gauge", "Scans per second reaching the pipeline.",
                    scan_rate_hz_.load()}});
  prometheus_source_and_map(out, c, s);
  if (p.updater) prometheus_live_updates(out, s.live_updates, p.updater->stats());
  if (p.postfilter) prometheus_postfilter_history(out, *p.postfilter);
  prometheus(out, {"refmap_clock_offset_seconds", "gauge", "Host minus sensor clock.",
                   c.clock_offset_ms * 1e-3});
  prometheus(out,
             {"refmap_queue_depth", "gauge", "Scans waiting in front of the Pre-Filter.",
              to_double(s.prefilter.queue_depth)},
             "{stage=\"prefilter\"}");
  if (const auto snap = p.pipe->snapshot()) {
    prometheus(
        out, {"refmap_map_version", "gauge", "Map snapshots published.", to_double(snap->version)});
  }
  if (const auto checkpointer = p.checkpointer.load()) {
    prometheus_checkpoints(out, checkpointer->stats());
  }
  prometheus_latency(out, "refmap_stage_latency_seconds",
                     "Per-scan latency of each pipeline stage.",
                     {{"prefilter", &s.prefilter.latency},
                      {"slam", &s.slam.latency},
                      {"raycast", &s.raycast},
                      {"registration", &s.registration},
                      {"push", &s.push}},
                     /*with_sum=*/true);
  if (p.motor) prometheus_motor(out, p.motor->health());
  if (p.pipe3d) prometheus_3d(out, *p.pipe3d);
  return out.str();
}

}  // namespace refmap::daemon
