// The end of a run (Service::finish_run): the source stopped, the pipelines finished in order,
// the final Post-Filter run, the final checkpoint, the recordings closed and the outputs written
// all or none (docs/refmapd.md, "Outputs").
#include <spdlog/spdlog.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "daemon/cloud/pcd_encoding.hpp"
#include "daemon/output_files.hpp"
#include "daemon/progress_report.hpp"
#include "daemon/run_outputs.hpp"
#include "daemon/service.hpp"
#include "daemon/service_parts.hpp"
#include "daemon/stats_json.hpp"

namespace refmap::daemon {

namespace {

// Map3dSnapshot -> the points of a PCD (label 0: a voxel centre carries no echo label).
std::string occupied_pcd(const std::vector<Eigen::Vector3f>& centres) {
  std::vector<cloud::CloudPoint> points;
  points.reserve(centres.size());
  for (const Eigen::Vector3f& c : centres) points.push_back({c.x(), c.y(), c.z(), 0.0f, 0});
  return cloud::encode_pcd_binary(points);
}

// The source stopped, then the pipelines finished in order: the 3D stage first (its last sweeps
// wait for the 2D poses), the motor, the 2D pipeline, the final 2D Post-Filter run.
void stop_pipelines(ServiceParts& p) {
  p.source->stop();
  p.source_thread.join();
  if (p.pipe3d) {  // before the 2D pipeline: the last sweeps wait for its poses
    const FinalRunWatch watch("final 3D Post-Filter", p.pipe3d->postfilter_progress());
    p.pipe3d->finish();
  }
  if (p.motor) {
    p.motor->stop();  // goal 0, torque off, while refmap-sim's pty (mode sim) still exists
    spdlog::info("refmapd: motor stopped (torque off)");
  }
  p.pipe->finish();
  if (p.postfilter) {
    {
      const FinalRunWatch watch("final 2D Post-Filter", p.postfilter->progress());
      p.postfilter->finish(/*run_at_end=*/true);
    }
    if (const std::size_t n = p.pipe->apply_pending_edits(); n > 0) {
      spdlog::info("refmapd: {} map update(s) from the Post-Filter applied", n);
    }
  }
}

// The final checkpoint, the session recording and the MCAP file: 0, or 1 when one failed.
int close_recordings(ServiceParts& p, const RunOptions& run) {
  int code = 0;
  if (const auto checkpointer = p.checkpointer.load();
      checkpointer && !checkpointer->final(*p.pipe)) {
    spdlog::error("refmapd: final checkpoint failed: {}", checkpointer->stats().last_error);
    code = 1;
  }
  if (p.recorder) p.recorder->close();
  if (p.mcap) {
    p.server->finish_recording();
    const std::uint64_t messages = p.mcap->messages();
    if (const std::string error = p.mcap->close(); !error.empty()) {
      spdlog::error("refmapd: --record-mcap: {}", error);
      code = 1;
    } else {
      spdlog::info("refmapd: {} messages recorded in {}", messages, run.record_mcap.string());
    }
  }
  return code;
}

// run.json's description of the run (the outputs' counters are added by add_run_outputs).
nlohmann::json run_info(const ServiceParts& p, const Config& config, const RunOptions& run,
                        const pipeline::Pipeline2dOptions& options, const std::string& reason) {
  nlohmann::json info = {
      {"source", to_string(config.mode)},
      {"input", p.source->input()},
      {"filters", options.filters ? "on" : "off"},
      {"overload", options.overload == pipeline::OverloadPolicy::DropOldest ? "drop" : "wait"},
      {"stop_reason", reason},
      {"command_line", run.flags_summary}};
  if (p.replay) {
    const scip::ReplayReport& r = p.replay->report();
    info["replay"] = {{"scans", r.scans},
                      {"parse_errors", r.parse_errors},
                      {"complete", r.complete()},
                      {"message", r.end_message}};
    if (!r.complete() && !r.stopped) spdlog::warn("refmapd: replay: {}", r.end_message);
  }
  if (p.pipe3d) {
    const pipeline::Pipeline3dStats st = p.pipe3d->stats();
    info["stats3d"] = {{"scans_in", st.scans_in},
                       {"scans_dropped", st.scans_dropped},
                       {"sweeps", st.sweeps},
                       {"sweeps_dropped", st.sweeps_dropped},
                       {"scans_without_angle", st.scans_without_angle},
                       {"horizontal_forwarded", st.horizontal_forwarded},
                       {"pose_timeouts", st.pose_timeouts},
                       {"postfilter_runs", st.postfilter_runs},
                       {"loop_closures", st.loop_closures},
                       {"stop_runs", st.stop_runs},
                       {"sweeps_not_kept", st.sweeps_not_kept},
                       {"evidence_sweeps", st.evidence_sweeps},
                       {"known_mirror_echoes", st.known_mirror_echoes},
                       {"history_bytes", st.history_bytes},
                       {"latency", latency3d_json(st)}};
    if (p.motor) info["motor"] = motor_health_json(p.motor->health());
  }
  return info;
}

// Stages every output of the run in `out`: the 2D map, trajectory and run.json, the objects,
// and with 3D the final map (after the last Post-Filter run) and its occupied voxel centres.
// False on the first failure (out.error() names the file).
bool stage_outputs(OutputSet& out, const ServiceParts& p, const nlohmann::json& info,
                   const std::function<nlohmann::json()>& objects_document) {
  bool staged = add_run_outputs(out, *p.pipe, info);
  if (staged && (p.postfilter || p.pipe3d)) {
    staged = out.add("objects.json", objects_document().dump(1) + "\n");
  }
  if (const slam3d::OccupancyMap3d* map3d = p.pipe3d ? p.pipe3d->map() : nullptr; staged && map3d) {
    staged = out.add("map3d.bt", map3d->to_bt()) &&
             out.add("cloud.pcd", occupied_pcd(map3d->occupied_centres()));
  }
  return staged;
}

}  // namespace

// With --keep-serving this runs when the source ends, and the final maps are served afterwards.
int Service::finish_run(const std::string& reason, const pipeline::Pipeline2dOptions& options) {
  ServiceParts& p = *parts_;
  stop_pipelines(p);
  running_ = false;
  p.finished = true;

  int code = close_recordings(p, run_);
  if (run_.output_dir.empty()) return code;
  const nlohmann::json info = run_info(p, config_, run_, options, reason);
  // All or none: a failure leaves the previous outputs whole (docs/refmapd.md, "Outputs").
  OutputSet out(run_.output_dir);
  const bool staged = stage_outputs(out, p, info, [this] {
    return objects_document(pipeline::postfilter::ObjectsSnapshot::kMaxBackprojected);
  });
  if (!staged || !out.commit()) {
    spdlog::error("refmapd: outputs not written ({}); the previous files in {} are unchanged",
                  out.error(), run_.output_dir.string());
    outputs_failed_ = true;
    code = kExitOutputsFailed;
  }
  return code;
}

}  // namespace refmap::daemon
