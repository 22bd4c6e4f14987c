#include "daemon/service_build.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <numbers>
#include <system_error>
#include <utility>
#include <vector>

#include "daemon/http/api_json.hpp"
#include "daemon/persistence/checkpoint_store.hpp"

namespace refmap::daemon {
namespace fs = std::filesystem;

namespace {

// checkpoint.resume: the last checkpoint in state_dir, or nullptr to start afresh. A damaged or
// incompatible checkpoint has been set aside (and is reported); an unreadable one stops start-up.
std::shared_ptr<const pipeline::SlamState> load_resume_state(const Config& c) {
  if (!c.checkpoint.resume) return nullptr;
  if (c.state_dir.empty()) throw SimError("checkpoint.resume needs state_dir (--state-dir)");
  persistence::CheckpointStore store(c.state_dir);
  persistence::LoadResult r = store.load(c.pipeline.slam.grid);
  switch (r.status) {
    case persistence::LoadStatus::Loaded:
      spdlog::info("refmapd: resuming from {}{}: {} scans, {} poses", store.path().string(),
                   r.from_previous ? " (previous generation: the newest was damaged)" : "",
                   r.checkpoint->state.scans, r.checkpoint->state.trajectory.size());
      return std::make_shared<pipeline::SlamState>(std::move(r.checkpoint->state));
    case persistence::LoadStatus::None:
      spdlog::info("refmapd: no checkpoint in {}: starting a new map", c.state_dir);
      return nullptr;
    case persistence::LoadStatus::Damaged:
    case persistence::LoadStatus::Incompatible:
      spdlog::warn("refmapd: checkpoint {} ({}); set aside, starting a new map",
                   std::string(persistence::to_string(r.status)),
                   r.error ? r.error->message : std::string("?"));
      return nullptr;
    case persistence::LoadStatus::Unreadable:
      break;
  }
  throw SimError("cannot read the checkpoint in " + c.state_dir + ": " +
                 (r.error ? r.error->message : std::string("?")));
}

// Where mode sim keeps the port file and, if needed, the built-in scene.
fs::path scratch_directory(const Config& c) {
  if (!c.state_dir.empty()) return fs::path(c.state_dir) / "sim";
  std::error_code ec;
  fs::path tmp = fs::temp_directory_path(ec);
  if (ec) tmp = "/tmp";
  return tmp / ("refmapd-" + std::to_string(::getpid()));
}

// What mode sim needs to know of a scene file: its `dimensions` (2 when absent: the 2D format has
// no such key; 0 when the file cannot be read, which refmap-sim reports itself) and, in 3D, the
// rate its rig turns at without a motor (docs/simulator-3d.md: rig.rpm 10, start_angle_deg 0).
struct SceneFacts {
  int dimensions = 0;
  double rig_rpm = 10.0, rig_start_deg = 0.0;
};
SceneFacts scene_facts(const fs::path& scene) {
  SceneFacts f;
  try {
    const YAML::Node root = YAML::LoadFile(scene.string());
    f.dimensions = root["dimensions"] ? root["dimensions"].as<int>() : 2;
    if (const YAML::Node rig = root["rig"]; rig && rig.IsMap()) {
      if (rig["rpm"]) f.rig_rpm = rig["rpm"].as<double>();
      if (rig["start_angle_deg"]) f.rig_start_deg = rig["start_angle_deg"].as<double>();
    }
  } catch (const std::exception&) {
    f.dimensions = 0;
  }
  return f;
}

// Mode sim: a scene and a configuration that disagree on the rig run, with a warning.
void warn_on_scene_mismatch(const fs::path& scene_file, const std::string& scene,
                            const Config& config, const pipeline::Pipeline3dOptions& options3d) {
  const SceneFacts facts = scene_facts(scene_file);
  const int dimensions = facts.dimensions;
  if (dimensions == 3 && config.rig_enabled &&
      options3d.angle_source == pipeline::RigAngleSource::ConstantRate &&
      (std::abs(facts.rig_rpm - options3d.constant_rpm) > 1e-9 ||
       std::abs(facts.rig_start_deg * std::numbers::pi / 180.0 -
                options3d.constant_start_angle_rad) > 1e-6)) {
    spdlog::warn(
        "refmapd: the scene's rig turns at {} rpm from {} deg, rig.rpm / rig.start_angle_rad say "
        "{} rpm from {} rad: the sweeps will be skewed",
        facts.rig_rpm, facts.rig_start_deg, options3d.constant_rpm,
        options3d.constant_start_angle_rad);
  }
  if (dimensions == 3 && !config.rig_enabled) {
    spdlog::warn(
        "refmapd: {} is a 3D scene (a spun scanner) but rig.enabled is false: its scans go to the "
        "2D pipeline as they are",
        scene);
  } else if (dimensions == 2 && config.rig_enabled) {
    spdlog::warn("refmapd: rig.enabled, but {} is a 2D scene: the scanner does not turn", scene);
  }
}

// The 2D pipeline and, with rig.enabled, the motor and the 3D stage in front of it; the sink the
// source feeds. 3D off: the source feeds the 2D pipeline directly, exactly as without issue 7.
scip::ScanSink& build_pipelines(ServiceParts& p, const Config& config,
                                const pipeline::Pipeline2dOptions& options,
                                const pipeline::Pipeline3dOptions& options3d) {
  p.pipe = std::make_unique<pipeline::Pipeline2d>(options, &p.observers, load_resume_state(config));
  p.pipe_for_updates = p.pipe.get();
  if (!config.rig_enabled) return *p.pipe;
  if (options3d.angle_source == pipeline::RigAngleSource::Motor) {
    motor::DynamixelOptions motor_options = config.motor;
    if (config.mode == Mode::Sim) {  // refmap-sim emulates the servo on a pty at this path
      p.motor_pty = scratch_directory(config) / "motor.pty";
      motor_options.device = p.motor_pty.string();
    }
    p.motor = std::make_unique<motor::DynamixelMotor>(motor_options);
  }
  auto listener = [&p, last = std::make_shared<std::vector<pipeline::Object3dInfo>>()](
                      const std::shared_ptr<const pipeline::Map3dSnapshot>& snap) {
    if (http::same_objects3d(*last, snap->objects)) return;
    *last = snap->objects;
    p.objects3d_changes.fetch_add(1, std::memory_order_release);
  };
  const pipeline::TrajectoryLog* poses =
      options3d.localisation == pipeline::Localisation::HorizontalLines ? &p.pipe->trajectory_log()
                                                                        : nullptr;
  p.pipe3d = std::make_unique<pipeline::Pipeline3d>(options3d, p.motor.get(), p.pipe.get(), poses,
                                                    listener);
  return *p.pipe3d;
}

// record: true records the scanner's bytes into state_dir's recordings (not in mode replay).
void add_recorder(ServiceParts& p, const Config& config) {
  if (!config.record) return;
  if (config.state_dir.empty()) throw SimError("record: true needs state_dir (--state-dir)");
  if (config.mode == Mode::Replay) {
    spdlog::warn("refmapd: record: true has no effect in mode replay (the capture exists)");
    return;
  }
  persistence::RecordOptions record;
  record.enabled = true;
  record.max_file_bytes = config.recording.max_file_bytes;
  record.max_files = static_cast<int>(config.recording.max_files);
  p.recorder = std::make_unique<persistence::SessionRecorder>(
      persistence::recordings_directory(config.state_dir), record);
}

void add_replay_source(ServiceParts& p, const Config& config, scip::ScanSink& sink) {
  if (config.replay.file.empty()) {
    throw SimError("mode replay needs replay.file (--replay FILE)");
  }
  if (!fs::exists(config.replay.file)) throw SimError("no such capture: " + config.replay.file);
  scip::ReplayOptions replay;
  replay.paced = config.replay.paced;
  replay.speed = config.replay.speed;
  replay.loop = config.replay.loop;
  auto source = std::make_unique<ReplayScanSource>(config.replay.file, replay, sink);
  p.replay = source.get();
  p.source = std::move(source);
}

// Mode sim: refmap-sim serving the scene (and the servo on a pty, with the motor).
void add_sim_source(ServiceParts& p, const Config& config, const scip::ClientOptions& client,
                    const pipeline::Pipeline3dOptions& options3d, scip::ScanSink& sink) {
  SimLaunch launch;
  launch.work_dir = scratch_directory(config);
  launch.remove_work_dir = config.state_dir.empty();  // refmapd-PID in the temporary directory
  launch.binary = find_sim_binary(config.sim.binary);
  launch.scene = resolve_scene(config.sim.scene, launch.work_dir);
  launch.speed = config.sim.speed;
  launch.loop = config.sim.loop;
  p.scene = launch.scene.string();
  warn_on_scene_mismatch(launch.scene, p.scene, config, options3d);
  if (!p.motor_pty.empty()) {
    std::error_code ec;
    fs::remove(p.motor_pty, ec);  // a stale link from an earlier run
    launch.extra_args = {"--motor-pty", p.motor_pty.string()};
  }
  p.source = std::make_unique<SimSource>(launch, client, sink, p.recorder.get());
  spdlog::info("refmapd: refmap-sim serves {} on {}{}", p.scene, p.source->input(),
               p.motor_pty.empty() ? "" : ", its servo on " + p.motor_pty.string());
}

void add_source(ServiceParts& p, const Config& config, const RunOptions& run,
                const pipeline::Pipeline3dOptions& options3d, scip::ScanSink& sink) {
  scip::ClientOptions client = config.scanner;
  client.stop_on_disconnect = run.stop_on_disconnect;
  switch (config.mode) {
    case Mode::Scanner:
      p.source = std::make_unique<ScannerSource>(client, sink, p.recorder.get());
      break;
    case Mode::Replay:
      add_replay_source(p, config, sink);
      break;
    case Mode::Sim:
      add_sim_source(p, config, client, options3d, sink);
      break;
  }
}

}  // namespace

pipeline::Pipeline2dOptions pipeline_options(const Config& config) {
  const bool live = config.mode != Mode::Replay;
  pipeline::Pipeline2dOptions options = config.pipeline;
  options.overload = config.overload.value_or(live ? pipeline::OverloadPolicy::DropOldest
                                                   : pipeline::OverloadPolicy::Backpressure);
  return options;
}

void add_observers(ServiceParts& p, const Config& config,
                   const pipeline::Pipeline2dOptions& options) {
  p.observers.add(&p.feed);
  p.observers.add(&p.track_log);
  if (!config.postfilter.enabled || !options.filters) return;
  pipeline::postfilter::PostFilterStageOptions pf;
  pf.filter = config.postfilter.filter;
  pf.loop = config.postfilter.loop;
  pf.loop_closure_trigger = config.postfilter.loop_closure;
  pf.lossless = options.overload == pipeline::OverloadPolicy::Backpressure;
  p.defer_updates = pf.lossless;
  pipeline::postfilter::PostFilterStage::OnRun on_run;
  if (config.postfilter.map_update) {
    auto updater = std::make_shared<pipeline::postfilter::MapUpdater>(p.pipe_for_updates,
                                                                      config.postfilter.update);
    p.updater = updater;
    on_run = [updater, &p](const auto& snap, const auto& filter) {
      // Replay: only the run at the end updates the map, so a replay gives the same map
      // however the threads are scheduled.
      if (p.defer_updates && snap.trigger != "end") return;
      (*updater)(snap, filter);
    };
  }
  p.postfilter = std::make_unique<pipeline::postfilter::PostFilterStage>(pf, std::move(on_run));
  p.observers.add(p.postfilter.get());
}

void build_parts(ServiceParts& p, const Config& config, const RunOptions& run,
                 const pipeline::Pipeline2dOptions& options) {
  // The 3D stage: its filters follow --filters too, its overload the 2D one's.
  pipeline::Pipeline3dOptions options3d = config.pipeline3d;
  options3d.filters = options3d.filters && options.filters;
  options3d.overload = options.overload;

  scip::ScanSink& sink = build_pipelines(p, config, options, options3d);
  add_recorder(p, config);
  add_source(p, config, run, options3d, sink);
  if (p.pipe3d) {
    spdlog::info(
        "refmapd: 3D on: rig angle from {}{}, localisation {}", to_string(options3d.angle_source),
        p.motor ? " on " + (p.motor_pty.empty() ? config.motor.device : p.motor_pty.string()) : "",
        options3d.localisation == pipeline::Localisation::HorizontalLines ? "horizontal_lines"
                                                                          : "fixed");
  }
  if (p.motor) p.motor->start(config.motor.rpm);
}

http::HttpOptions to_http_options(const HttpConfig& c) {
  http::HttpOptions o;
  o.address = c.address;
  o.port = c.port;
  o.token = c.token;
  o.max_header_bytes = c.max_header_bytes;
  o.max_body_bytes = c.max_body_bytes;
  o.allowed_origins = c.allowed_origins;
  o.max_connections = static_cast<int>(c.max_connections);
  o.max_connections_per_address = static_cast<int>(c.max_connections_per_address);
  o.request_head_timeout_s = c.request_head_timeout_s;
  o.idle_timeout_s = c.idle_timeout_s;
  o.rate_limit_per_s = c.rate_limit_per_s;
  o.rate_limit_burst = c.rate_burst;
  o.live_map_rate_hz = c.live_map_rate_hz;
  o.live_queue_frames = static_cast<int>(c.live_queue_frames);
  o.live_drop_limit = static_cast<int>(c.live_drop_limit);
  o.map3d_wait_s = c.map3d_wait_s;
  return o;
}

}  // namespace refmap::daemon
