#include "daemon/service.hpp"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <thread>

#include "daemon/cloud/pcd_encoding.hpp"
#include "daemon/http/api_json.hpp"
#include "daemon/http/api_server.hpp"
#include "daemon/http/mcap_recorder.hpp"
#include "daemon/objects_json.hpp"
#include "daemon/persistence/checkpoint_store.hpp"
#include "daemon/persistence/checkpointer.hpp"
#include "daemon/persistence/session_recorder.hpp"
#include "daemon/progress_report.hpp"
#include "daemon/run_outputs.hpp"
#include "daemon/scan_source.hpp"
#include "daemon/systemd/heartbeat_watchdog.hpp"
#include "daemon/systemd/logging.hpp"
#include "daemon/systemd/service_notifier.hpp"
#include "daemon/track_log.hpp"
#include "drivers/motor/dynamixel_motor.hpp"
#include "pipeline/observer_fanout.hpp"
#include "pipeline/postfilter/map_updater.hpp"
#include "pipeline/postfilter/postfilter_stage.hpp"

namespace refmap::daemon {
namespace fs = std::filesystem;

namespace {

persistence::CheckpointOptions checkpoint_options(const Config& c) {
  persistence::CheckpointOptions o;
  o.directory = c.state_dir;
  o.interval_s = c.checkpoint.interval_s;
  o.resume = c.checkpoint.resume;
  return o;
}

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

systemd::WatchdogOptions watchdog_options(const Config& c) {
  systemd::WatchdogOptions o;
  o.stall_limit = std::chrono::milliseconds(static_cast<std::int64_t>(c.watchdog_stall_s * 1000.0));
  return o;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Where mode sim keeps the port file and, if needed, the built-in scene.
fs::path scratch_directory(const Config& c) {
  if (!c.state_dir.empty()) return fs::path(c.state_dir) / "sim";
  std::error_code ec;
  fs::path tmp = fs::temp_directory_path(ec);
  if (ec) tmp = "/tmp";
  return tmp / ("refmapd-" + std::to_string(::getpid()));
}

void prometheus(std::ostringstream& out, const char* name, const char* type, const char* help,
                double value, const std::string& labels = {}) {
  out << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n'
      << name << labels << ' ' << value << '\n';
}

// One gauge per edge of the explored extent; none while the map is empty.
void prometheus_map_extent(std::ostringstream& out, const pipeline::MapSizeStats& m) {
  if (m.empty) return;
  out << "# HELP refmap_map_extent_meters Explored extent of the 2D map (its allocated partitions).\n"
         "# TYPE refmap_map_extent_meters gauge\n";
  static constexpr std::array<const char*, 4> kEdges{"x_min", "y_min", "x_max", "y_max"};
  for (std::size_t i = 0; i < kEdges.size(); ++i) {
    out << "refmap_map_extent_meters{edge=\"" << kEdges[i] << "\"} " << m.extent_m[i] << '\n';
  }
}

void prometheus_latency(std::ostringstream& out, const pipeline::PipelineStats& s) {
  out << "# HELP refmap_stage_latency_seconds Per-scan latency of each pipeline stage.\n"
         "# TYPE refmap_stage_latency_seconds summary\n";
  const std::pair<const char*, const pipeline::LatencySummary*> stages[] = {
      {"prefilter", &s.prefilter.latency}, {"slam", &s.slam.latency}, {"raycast", &s.raycast},
      {"registration", &s.registration},   {"push", &s.push}};
  for (const auto& [stage, l] : stages) {
    const std::string base = std::string("refmap_stage_latency_seconds{stage=\"") + stage + "\"";
    out << base << ",quantile=\"0.5\"} " << l->median_us * 1e-6 << '\n'
        << base << ",quantile=\"0.99\"} " << l->p99_us * 1e-6 << '\n'
        << "refmap_stage_latency_seconds_sum{stage=\"" << stage << "\"} "
        << l->mean_us * 1e-6 * static_cast<double>(l->count) << '\n'
        << "refmap_stage_latency_seconds_count{stage=\"" << stage << "\"} " << l->count << '\n';
  }
}

// The live map updates (issue 15): what the SLAM stage applied of them and what the Post-Filter
// recomputed (docs/map-update.md, "Live map updates").
nlohmann::json live_updates_json(const pipeline::LiveUpdateStats& u, const pipeline::postfilter::MapUpdaterStats& m) {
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
          {"slice_latency", latency_to_json(u.slice_latency)}};
}

void prometheus_live_updates(std::ostringstream& out, const pipeline::LiveUpdateStats& u,
                             const pipeline::postfilter::MapUpdaterStats& m) {
  const auto d = [](auto v) { return static_cast<double>(v); };
  prometheus(out, "refmap_postfilter_updates_submitted_total", "counter", "Object map updates handed to the SLAM stage.", d(m.submitted));
  prometheus(out, "refmap_postfilter_updates_recomputed_total", "counter", "Object map updates recomputed (conflicted or dropped).", d(m.recomputed));
  prometheus(out, "refmap_postfilter_updates_applied_total", "counter", "Live map updates (deltas) applied.", d(u.updates_applied));
  prometheus(out, "refmap_postfilter_updates_conflicted_total", "counter", "Live map updates with a cell SLAM wrote since (recomputed).", d(u.updates_conflicted));
  prometheus(out, "refmap_postfilter_updates_dropped_total", "counter", "Live map updates dropped: reset, relocalisation or lost track since.", d(u.updates_dropped));
  prometheus(out, "refmap_postfilter_update_cells_applied_total", "counter", "Cells written by live map updates.", d(u.cells_applied));
  prometheus(out, "refmap_postfilter_update_cells_conflicted_total", "counter", "Cells of live map updates left as SLAM wrote them since.", d(u.cells_conflicted));
  prometheus(out, "refmap_postfilter_update_cells_pending", "gauge", "Cells of live map updates not yet applied.", d(u.cells_pending));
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

nlohmann::json motor_health_json(const motor::MotorHealth& h) {
  return {{"state", std::string(motor::to_string(h.state))},
          {"readings", h.readings},
          {"ring_overflows", h.ring_overflows},
          {"timeouts", h.timeouts},
          {"retries", h.retries},
          {"bad_crc", h.bad_crc},
          {"malformed", h.malformed},
          {"status_errors", h.status_errors},
          {"alerts", h.alerts},
          {"stalls", h.stalls},
          {"over_temperature", h.over_temperature},
          {"watchdog_expiries", h.watchdog_expiries},
          {"sessions", h.sessions},
          {"reconnects", h.reconnects},
          {"open_failures", h.open_failures},
          {"start_failures", h.start_failures},
          {"hardware_error", h.hardware_error},
          {"temperature_c", h.temperature_c},
          {"model_number", h.model_number},
          {"angle_rad", h.angle_rad}};
}

// Map3dSnapshot -> the points of a PCD (label 0: a voxel centre carries no echo label).
std::string occupied_pcd(const std::vector<Eigen::Vector3f>& centres) {
  std::vector<cloud::CloudPoint> points;
  points.reserve(centres.size());
  for (const Eigen::Vector3f& c : centres) points.push_back({c.x(), c.y(), c.z(), 0.0f, 0});
  return cloud::encode_pcd_binary(points);
}

}  // namespace

struct Service::Parts {
  LiveFeed feed{16};
  TrackLog track_log;  // a lost / recovered 2D track, once each
  // The Post-Filter stage and the fan-out exist before the pipeline that calls them.
  pipeline::Pipeline2d* pipe_for_updates = nullptr;  // set once the pipeline exists
  bool defer_updates = false;  // replay: map updates at the end only (deterministic)
  std::unique_ptr<pipeline::postfilter::PostFilterStage> postfilter;
  std::shared_ptr<pipeline::postfilter::MapUpdater> updater;  // with postfilter.map_update
  pipeline::ObserverFanout observers;
  std::unique_ptr<pipeline::Pipeline2d> pipe;
  // With state_dir. Published: SIGHUP may replace it while the server's thread holds the old one.
  std::atomic<std::shared_ptr<persistence::Checkpointer>> checkpointer;
  std::unique_ptr<persistence::SessionRecorder> recorder;   // with record: true; outlives source
  std::unique_ptr<ScanSource> source;
  ReplayScanSource* replay = nullptr;  // when mode replay
  // Issue 7, with rig.enabled. Declared after the source, so destroyed before it: the motor's
  // torque-off still reaches refmap-sim's pty; the 3D stage goes before the motor it reads.
  std::atomic<std::uint64_t> objects3d_changes{0};  // the 3D objects changed this often (outlives pipe3d)
  std::unique_ptr<motor::RotatingRigMotor> motor;  // rig.angle_source: motor
  std::unique_ptr<pipeline::Pipeline3d> pipe3d;
  std::thread source_thread;
  std::atomic<bool> source_ended{false};
  std::atomic<bool> finished{false};  // the pipelines finished and the outputs written
  std::unique_ptr<http::foxglove::McapRecorder> mcap;  // --record-mcap; outlives the server writing to it
  std::unique_ptr<http::ApiServer> server;
  systemd::ServiceNotifier notifier;
  std::atomic<std::shared_ptr<systemd::HeartbeatWatchdog>> watchdog;  // replaced by SIGHUP, as above
  std::string scene;  // mode sim
  fs::path motor_pty;  // mode sim with the motor: refmap-sim's emulated servo

  // The busiest stage of both pipelines (the systemd watchdog's probe).
  std::chrono::nanoseconds stalled_for() const {
    const auto two = pipe->stalled_for();
    return pipe3d ? std::max(two, pipe3d->stalled_for()) : two;
  }
};

Service::Service(Config config, RunOptions run)
    : config_(std::move(config)), run_(std::move(run)), started_(std::chrono::steady_clock::now()) {}

Service::~Service() = default;

int Service::run(StopSignal& signals) {
  published_.store(std::make_shared<const Config>(config_));
  parts_ = std::make_unique<Parts>();
  Parts& p = *parts_;
  const bool live = config_.mode != Mode::Replay;

  pipeline::Pipeline2dOptions options = config_.pipeline;
  options.overload = config_.overload.value_or(live ? pipeline::OverloadPolicy::DropOldest
                                                    : pipeline::OverloadPolicy::Backpressure);
  p.observers.add(&p.feed);
  p.observers.add(&p.track_log);
  if (config_.postfilter.enabled && options.filters) {
    pipeline::postfilter::PostFilterStageOptions pf;
    pf.filter = config_.postfilter.filter;
    pf.loop = config_.postfilter.loop;
    pf.loop_closure_trigger = config_.postfilter.loop_closure;
    pf.lossless = options.overload == pipeline::OverloadPolicy::Backpressure;
    p.defer_updates = pf.lossless;
    pipeline::postfilter::PostFilterStage::OnRun on_run;
    if (config_.postfilter.map_update) {
      auto updater = std::make_shared<pipeline::postfilter::MapUpdater>(p.pipe_for_updates, config_.postfilter.update);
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

  // The 3D stage: its filters follow --filters too, its overload the 2D one's.
  pipeline::Pipeline3dOptions options3d = config_.pipeline3d;
  options3d.filters = options3d.filters && options.filters;
  options3d.overload = options.overload;

  try {
    p.pipe = std::make_unique<pipeline::Pipeline2d>(options, &p.observers, load_resume_state(config_));
    p.pipe_for_updates = p.pipe.get();
    // 3D off: the source feeds the 2D pipeline directly, exactly as without issue 7.
    scip::ScanSink* sink = p.pipe.get();
    if (config_.rig_enabled) {
      if (options3d.angle_source == pipeline::RigAngleSource::Motor) {
        motor::DynamixelOptions motor_options = config_.motor;
        if (config_.mode == Mode::Sim) {  // refmap-sim emulates the servo on a pty at this path
          p.motor_pty = scratch_directory(config_) / "motor.pty";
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
          options3d.localisation == pipeline::Localisation::HorizontalLines ? &p.pipe->trajectory_log() : nullptr;
      p.pipe3d = std::make_unique<pipeline::Pipeline3d>(options3d, p.motor.get(), p.pipe.get(), poses, listener);
      sink = p.pipe3d.get();
    }
    if (config_.record) {
      if (config_.state_dir.empty()) throw SimError("record: true needs state_dir (--state-dir)");
      if (config_.mode == Mode::Replay) {
        spdlog::warn("refmapd: record: true has no effect in mode replay (the capture exists)");
      } else {
        persistence::RecordOptions record;
        record.enabled = true;
        record.max_file_bytes = config_.recording.max_file_bytes;
        record.max_files = static_cast<int>(config_.recording.max_files);
        p.recorder = std::make_unique<persistence::SessionRecorder>(
            persistence::recordings_directory(config_.state_dir), record);
      }
    }
    scip::ClientOptions client = config_.scanner;
    client.stop_on_disconnect = run_.stop_on_disconnect;
    switch (config_.mode) {
      case Mode::Scanner:
        p.source = std::make_unique<ScannerSource>(client, *sink, p.recorder.get());
        break;
      case Mode::Replay: {
        if (config_.replay.file.empty()) throw SimError("mode replay needs replay.file (--replay FILE)");
        if (!fs::exists(config_.replay.file)) throw SimError("no such capture: " + config_.replay.file);
        scip::ReplayOptions replay;
        replay.paced = config_.replay.paced;
        replay.speed = config_.replay.speed;
        replay.loop = config_.replay.loop;
        auto source = std::make_unique<ReplayScanSource>(config_.replay.file, replay, *sink);
        p.replay = source.get();
        p.source = std::move(source);
        break;
      }
      case Mode::Sim: {
        SimLaunch launch;
        launch.work_dir = scratch_directory(config_);
        launch.remove_work_dir = config_.state_dir.empty();  // refmapd-PID in the temporary directory
        launch.binary = find_sim_binary(config_.sim.binary);
        launch.scene = resolve_scene(config_.sim.scene, launch.work_dir);
        launch.speed = config_.sim.speed;
        launch.loop = config_.sim.loop;
        p.scene = launch.scene.string();
        const SceneFacts scene = scene_facts(launch.scene);
        const int dimensions = scene.dimensions;
        if (dimensions == 3 && config_.rig_enabled && options3d.angle_source == pipeline::RigAngleSource::ConstantRate &&
            (std::abs(scene.rig_rpm - options3d.constant_rpm) > 1e-9 ||
             std::abs(scene.rig_start_deg * std::numbers::pi / 180.0 - options3d.constant_start_angle_rad) > 1e-6)) {
          spdlog::warn("refmapd: the scene's rig turns at {} rpm from {} deg, rig.rpm / rig.start_angle_rad say {} rpm "
                       "from {} rad: the sweeps will be skewed", scene.rig_rpm, scene.rig_start_deg,
                       options3d.constant_rpm, options3d.constant_start_angle_rad);
        }
        if (dimensions == 3 && !config_.rig_enabled) {
          spdlog::warn("refmapd: {} is a 3D scene (a spun scanner) but rig.enabled is false: its scans go to the "
                       "2D pipeline as they are", p.scene);
        } else if (dimensions == 2 && config_.rig_enabled) {
          spdlog::warn("refmapd: rig.enabled, but {} is a 2D scene: the scanner does not turn", p.scene);
        }
        if (!p.motor_pty.empty()) {
          std::error_code ec;
          fs::remove(p.motor_pty, ec);  // a stale link from an earlier run
          launch.extra_args = {"--motor-pty", p.motor_pty.string()};
        }
        p.source = std::make_unique<SimSource>(launch, client, *sink, p.recorder.get());
        spdlog::info("refmapd: refmap-sim serves {} on {}{}", p.scene, p.source->input(),
                     p.motor_pty.empty() ? "" : ", its servo on " + p.motor_pty.string());
        break;
      }
    }
    if (p.pipe3d) {
      spdlog::info("refmapd: 3D on: rig angle from {}{}, localisation {}", to_string(options3d.angle_source),
                   p.motor ? " on " + (p.motor_pty.empty() ? config_.motor.device : p.motor_pty.string()) : "",
                   options3d.localisation == pipeline::Localisation::HorizontalLines ? "horizontal_lines" : "fixed");
    }
    if (p.motor) p.motor->start(config_.motor.rpm);
  } catch (const std::exception& e) {
    spdlog::error("refmapd: {}", e.what());
    return 1;
  }

  if (!run_.record_mcap.empty() && !config_.http.enabled) {
    spdlog::error("refmapd: --record-mcap records what the map server publishes: it needs the server (not --http off)");
    return 1;
  }
  if (config_.http.enabled) {
    p.server = std::make_unique<http::ApiServer>(to_http_options(config_.http), *this, &p.feed,
                                                 &p.pipe->trajectory_log());
    if (!run_.record_mcap.empty()) {
      p.mcap = std::make_unique<http::foxglove::McapRecorder>(run_.record_mcap, p.pipe3d != nullptr, "refmapd");
      if (!p.mcap->error().empty()) {
        spdlog::error("refmapd: --record-mcap: {}", p.mcap->error());
        return 1;
      }
      p.server->record_to(p.mcap.get());
    }
    if (const std::string error = p.server->start(); !error.empty()) {
      spdlog::error("refmapd: http: {}", error);
      return 1;
    }
    const std::string base = "http://" + config_.http.address + ":" + std::to_string(p.server->port());
    spdlog::info("refmapd: serving {}/api/v1/map.png, {}/api/v1/status, live: ws://{}:{}/api/v1/live",
                 base, base, config_.http.address, p.server->port());
  }

  if (!config_.state_dir.empty()) {
    auto checkpointer = std::make_shared<persistence::Checkpointer>(
        checkpoint_options(config_), [this] { return objects()["objects"]; },
        nlohmann::json{{"mode", to_string(config_.mode)}});
    checkpointer->start(*p.pipe);
    p.checkpointer.store(std::move(checkpointer));
  }

  running_ = true;
  p.source_thread = std::thread([this, &p, &signals] {
    p.source->run();
    p.source_ended = true;
    if (!run_.keep_serving) signals.raise();
  });
  spdlog::info("refmapd: mode {}: {} (filters {})", to_string(config_.mode), p.source->input(),
               options.filters ? "on" : "off");

  {
    auto watchdog = std::make_shared<systemd::HeartbeatWatchdog>(
        p.notifier, watchdog_options(config_), [&p] { return p.stalled_for(); },
        [this] { return status_line(); });
    watchdog->start();
    p.watchdog.store(std::move(watchdog));
  }

  // The end of the run: the source stopped, the pipelines finished in order (the 3D stage
  // first: its last sweeps wait for the 2D poses), the final Post-Filter runs, the outputs. With
  // --keep-serving this runs when the source ends, and the final maps are served afterwards.
  auto finish_run = [&](const std::string& reason) -> int {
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
    running_ = false;
    p.finished = true;

    int code = 0;
    if (const auto checkpointer = p.checkpointer.load(); checkpointer && !checkpointer->final(*p.pipe)) {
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
        spdlog::info("refmapd: {} messages recorded in {}", messages, run_.record_mcap.string());
      }
    }
    if (!run_.output_dir.empty()) {
      nlohmann::json info = {{"source", to_string(config_.mode)},
                             {"input", p.source->input()},
                             {"filters", options.filters ? "on" : "off"},
                             {"overload", options.overload == pipeline::OverloadPolicy::DropOldest ? "drop" : "wait"},
                             {"stop_reason", reason},
                             {"command_line", run_.flags_summary}};
      if (p.replay) {
        const scip::ReplayReport& r = p.replay->report();
        info["replay"] = {{"scans", r.scans}, {"parse_errors", r.parse_errors},
                          {"complete", r.complete()}, {"message", r.end_message}};
        if (!r.complete() && !r.stopped) spdlog::warn("refmapd: replay: {}", r.end_message);
      }
      if (p.pipe3d) {
        const pipeline::Pipeline3dStats st = p.pipe3d->stats();
        info["stats3d"] = {{"scans_in", st.scans_in}, {"scans_dropped", st.scans_dropped}, {"sweeps", st.sweeps},
                           {"sweeps_dropped", st.sweeps_dropped}, {"scans_without_angle", st.scans_without_angle},
                           {"horizontal_forwarded", st.horizontal_forwarded}, {"pose_timeouts", st.pose_timeouts},
                           {"postfilter_runs", st.postfilter_runs},
                           {"latency", {{"assembly", latency_to_json(st.assembly)},
                                        {"prefilter", latency_to_json(st.prefilter)},
                                        {"insertion", latency_to_json(st.insertion)},
                                        {"postfilter", latency_to_json(st.postfilter)}}}};
        if (p.motor) info["motor"] = motor_health_json(p.motor->health());
      }
      // All or none: a failure leaves the previous outputs whole (docs/refmapd.md, "Outputs").
      OutputSet out(run_.output_dir);
      bool staged = add_run_outputs(out, *p.pipe, info);
      if (staged && (p.postfilter || p.pipe3d)) {
        const nlohmann::json objects = objects_document(pipeline::postfilter::ObjectsSnapshot::kMaxBackprojected);
        staged = out.add("objects.json", objects.dump(1) + "\n");
      }
      if (const slam3d::OccupancyMap3d* map3d = p.pipe3d ? p.pipe3d->map() : nullptr; staged && map3d) {
        // The final map (after the last Post-Filter run), and its occupied voxel centres.
        staged = out.add("map3d.bt", map3d->to_bt()) && out.add("cloud.pcd", occupied_pcd(map3d->occupied_centres()));
      }
      if (!staged || !out.commit()) {
        spdlog::error("refmapd: outputs not written ({}); the previous files in {} are unchanged", out.error(),
                      run_.output_dir.string());
        outputs_failed_ = true;
        code = kExitOutputsFailed;
      }
    }
    return code;
  };

  // On a terminal, the replay's progress line until the source ends (docs/refmapd.md).
  std::optional<ReplayProgress> replay_progress;
  if (p.replay) replay_progress.emplace(*p.replay, config_.replay.loop);
  rate_time_ = std::chrono::steady_clock::now();
  bool ready = false;
  std::string reason;
  int code = 0;
  for (;;) {
    const StopSignal::Event event = signals.wait_event(0.25);
    sample_rate();
    if (replay_progress) p.source_ended ? replay_progress->finish() : replay_progress->update();
    if (run_.keep_serving && p.source_ended && !p.finished) {
      spdlog::info("refmapd: the source ended: finishing the pipelines, then serving the final maps until a signal");
      code = finish_run("source ended");
    }
    if (!ready) {
      const std::string link = p.source->link();
      if (link == "streaming" || link == "replaying" || link == "ended") {
        p.notifier.ready();
        ready = true;
      }
    }
    if (event.kind == StopSignal::Event::Kind::Stop) {
      if (event.reason == "source ended" && run_.keep_serving) continue;
      reason = event.reason;
      break;
    }
    if (event.kind == StopSignal::Event::Kind::Reload) reload();
    if (run_.duration_s > 0 && seconds_since(started_) >= run_.duration_s) {
      reason = "duration";
      break;
    }
  }

  if (replay_progress) replay_progress->finish();  // its newline before the log goes on
  spdlog::info("refmapd: stopping ({})", reason);
  p.notifier.stopping();
  if (!p.finished) code = finish_run(reason);
  const auto stats = p.pipe->stats();
  spdlog::info("refmapd: {} scans processed, {} dropped, {} rejected registrations{}",
               stats.slam.processed, stats.dropped_total(), stats.rejected_registrations,
               run_.output_dir.empty() || outputs_failed_ ? "" : "; outputs in " + run_.output_dir.string());
  if (p.server) p.server->stop();
  p.watchdog.load()->stop();
  return code;
}

void Service::sample_rate() {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - rate_time_).count();
  if (dt < 1.0) return;
  // With 3D on the 2D pipeline sees only the near-horizontal scans: count what the source sends.
  const std::uint64_t scans = parts_->pipe3d ? parts_->pipe3d->stats().scans_in : parts_->pipe->stats().scans_in;
  scan_rate_hz_.store(static_cast<double>(scans - rate_scans_) / dt, std::memory_order_relaxed);
  rate_scans_ = scans;
  rate_time_ = now;
}

std::string Service::status_line() const {
  const Parts& p = *parts_;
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
  const Parts& p = *parts_;
  const auto cfg = published_.load();  // the server's thread: the published configuration
  const auto s = p.pipe->stats();
  const SourceCounters c = p.source->counters();
  nlohmann::json j = {
      {"mode", to_string(cfg->mode)},
      {"uptime_s", seconds_since(started_)},
      {"running", running_.load()},
      {"finished", p.finished.load()},  // --keep-serving: the pipelines finished, the final maps served
      {"source",
       {{"input", p.source->input()},
        {"link", p.source->link()},
        {"ended", p.source_ended.load()},
        {"scan_rate_hz", scan_rate_hz_.load()}}},
      {"counters",
       {{"scans_received", c.scans},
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
        {"live_feed_dropped", p.feed.dropped()},
        {"map_edits", s.map_edits},
        {"map_resets", s.map_resets},
        {"reloads", reloads_.load()}}},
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
  if (p.postfilter) {
    const auto ps = p.postfilter->stats();
    const auto snap = p.postfilter->objects();
    j["postfilter"] = {{"scans_stored", ps.scans_stored}, {"scans_dropped", ps.scans_dropped},
                       {"loop_closures", ps.loop_closures}, {"runs", ps.runs},
                       {"last_run_ms", ps.last_run_ms}, {"history_bytes", ps.history_bytes},
                       {"history_budget_bytes", ps.history_budget_bytes},
                       {"history_compactions", ps.history_compactions},
                       {"history_decimated_scans", ps.history_decimated_scans},
                       {"history_summarised_scans", ps.history_summarised_scans},
                       {"objects_version", snap->version}};
    if (p.updater) j["postfilter"]["map_updates"] = live_updates_json(s.live_updates, p.updater->stats());
  }
  if (!p.scene.empty()) j["source"]["scene"] = p.scene;
  j["rig"] = {{"enabled", cfg->rig_enabled}};
  if (p.pipe3d) {
    const pipeline::Pipeline3dOptions& o = p.pipe3d->options();
    j["rig"]["angle_source"] = to_string(o.angle_source);
    j["rig"]["rpm"] = o.angle_source == pipeline::RigAngleSource::Motor ? cfg->motor.rpm : o.constant_rpm;
    if (p.motor) {
      j["motor"] = motor_health_json(p.motor->health());
      j["motor"]["device"] = p.motor_pty.empty() ? cfg->motor.device : p.motor_pty.string();
    }
    const pipeline::Pipeline3dStats st = p.pipe3d->stats();
    j["map3d"] = {{"scans_in", st.scans_in},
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
                  {"echoes", {{"total", st.echoes}, {"valid", st.valid}, {"surface", st.surface},
                              {"affected", st.affected}, {"invalid", st.invalid}, {"out_of_range", st.out_of_range},
                              {"robot_body", st.robot_body}, {"outliers", st.outliers}}},
                  {"objects_found", st.objects},
                  {"latency",
                   {{"assembly", latency_to_json(st.assembly)},
                    {"prefilter", latency_to_json(st.prefilter)},
                    {"insertion", latency_to_json(st.insertion)},
                    {"postfilter", latency_to_json(st.postfilter)}}}};
    // The map-wide counts are made on request: this read asks for the next sweep's.
    p.pipe3d->request_map_parts(pipeline::kMap3dOccupied);
    if (const auto snap = p.pipe3d->snapshot()) {
      j["map3d"]["version"] = snap->version;
      j["map3d"]["final"] = snap->final;
      j["map3d"]["occupied_voxels"] = snap->occupied_voxels();
      j["map3d"]["occupied_version"] = snap->occupied.version;  // the snapshot they were counted in
      j["map3d"]["cloud_points"] = snap->cloud.size();
      j["map3d"]["resolution"] = snap->resolution_m;
      j["map3d"]["memory_bytes"] = snap->memory_bytes;
      j["map3d"]["objects"] = snap->objects.size();
      j["map3d"]["encodings"] = {{"binary", st.binary_encodings}, {"occupied", st.occupied_encodings}};
    } else {
      j["map3d"]["version"] = 0;
    }
  }
  const auto& log = p.pipe->trajectory_log();
  if (const std::size_t n = log.size(); n > 0) {
    const pipeline::TrajectoryEntry& e = log.at(n - 1);
    j["pose"] = {{"x", e.pose.x}, {"y", e.pose.y}, {"yaw", e.pose.yaw},
                 {"sequence", e.sequence}, {"accepted", e.accepted}};
  } else {
    j["pose"] = nullptr;
  }
  if (const auto snap = p.pipe->snapshot()) {
    j["map"] = {{"version", snap->version}, {"scans", snap->scans}, {"width", snap->grid.width},
                {"height", snap->grid.height}, {"resolution", snap->grid.resolution}};
  } else {
    j["map"] = nullptr;
  }
  if (p.server) j["http"] = {{"port", p.server->port()}};
  if (const auto checkpointer = p.checkpointer.load()) {
    const persistence::CheckpointerStats cs = checkpointer->stats();
    j["checkpoint"] = {{"directory", cfg->state_dir}, {"written", cs.written}, {"failures", cs.failures},
                       {"skipped", cs.skipped}, {"timeouts", cs.timeouts}, {"last_bytes", cs.last_bytes},
                       {"last_duration_ms", cs.last_duration_ms}, {"last_unix_ns", cs.last_unix_ns},
                       {"last_scans", cs.last_scans}, {"last_error", cs.last_error}};
  }
  if (p.recorder) {
    const persistence::RecorderStats r = p.recorder->stats();
    j["recording"] = {{"current", r.current.string()}, {"files_started", r.files_started},
                      {"files_deleted", r.files_deleted}, {"bytes", r.bytes_written}, {"error", r.error}};
  }
  if (const auto watchdog = p.watchdog.load()) {
    j["watchdog"] = {{"pings", watchdog->pings()}, {"stalled", watchdog->stalled()},
                     {"stalls", watchdog->stalls()}};
  }
  return j;
}

std::shared_ptr<const pipeline::MapSnapshot> Service::map() const { return parts_->pipe->snapshot(); }

nlohmann::json Service::objects_document(std::size_t max_points) const {
  nlohmann::json j;
  if (!parts_ || !parts_->postfilter) {
    j = {{"version", 0}, {"objects", nlohmann::json::array()}, {"backprojected_points", nlohmann::json::array()}};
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

std::string Service::metrics() const {
  const Parts& p = *parts_;
  const auto s = p.pipe->stats();
  const SourceCounters c = p.source->counters();
  std::ostringstream out;
  out.precision(9);
  prometheus(out, "refmap_uptime_seconds", "gauge", "Seconds since refmapd started.", seconds_since(started_));
  prometheus(out, "refmap_link_up", "gauge", "1 while the scanner streams or the replay runs.",
             p.source->link() == "streaming" || p.source->link() == "replaying" ? 1.0 : 0.0);
  prometheus(out, "refmap_scan_rate_hz", "gauge", "Scans per second reaching the pipeline.", scan_rate_hz_.load());
  prometheus(out, "refmap_scans_received_total", "counter", "Scans decoded by the driver.", static_cast<double>(c.scans));
  prometheus(out, "refmap_scans_processed_total", "counter", "Scans through the SLAM stage.", static_cast<double>(s.slam.processed));
  prometheus(out, "refmap_scans_dropped_total", "counter", "Scans dropped under overload.", static_cast<double>(s.dropped_total()));
  prometheus(out, "refmap_check_errors_total", "counter", "SCIP replies discarded for a bad check character.", static_cast<double>(c.check_errors));
  prometheus(out, "refmap_parse_errors_total", "counter", "SCIP parse errors (any kind).", static_cast<double>(c.parse_errors));
  prometheus(out, "refmap_reconnects_total", "counter", "Scanner connections after the first.", static_cast<double>(c.reconnects));
  prometheus(out, "refmap_stalls_total", "counter", "Scanner streams that stalled.", static_cast<double>(c.stalls));
  prometheus(out, "refmap_connect_failures_total", "counter", "Failed connection attempts.", static_cast<double>(c.connect_failures));
  prometheus(out, "refmap_rejected_registrations_total", "counter", "Scans whose registration was rejected.", static_cast<double>(s.rejected_registrations));
  prometheus(out, "refmap_map_bytes", "gauge", "Memory of the 2D map (tiles and tile table).", static_cast<double>(s.map.bytes));
  prometheus(out, "refmap_map_tiles", "gauge", "Allocated partitions of the 2D map.", static_cast<double>(s.map.tiles));
  prometheus(out, "refmap_map_refused_cells_total", "counter", "Cell updates the map memory cap refused.", static_cast<double>(s.map.refused_cells));
  prometheus_map_extent(out, s.map);
  prometheus(out, "refmap_relocalisations_total", "counter", "Scans whose pose the wide search found after a failed registration.", static_cast<double>(s.relocalisations));
  prometheus(out, "refmap_wide_searches_total", "counter", "Wide searches run (local registration failed or ambiguous).", static_cast<double>(s.wide_searches));
  prometheus(out, "refmap_track_lost", "gauge", "1 while the 2D SLAM has lost its track.", s.track_lost ? 1.0 : 0.0);
  if (p.updater) prometheus_live_updates(out, s.live_updates, p.updater->stats());
  if (p.postfilter) {
    const auto ps = p.postfilter->stats();
    prometheus(out, "refmap_postfilter_history_bytes", "gauge", "Memory of the 2D Post-Filter's scan history.", static_cast<double>(ps.history_bytes));
    prometheus(out, "refmap_postfilter_history_budget_bytes", "gauge", "postfilter.history_max_mb in bytes (0: unbounded).", static_cast<double>(ps.history_budget_bytes));
    prometheus(out, "refmap_postfilter_history_compactions_total", "counter", "Compaction passes of the history over its budget.", static_cast<double>(ps.history_compactions));
    prometheus(out, "refmap_postfilter_history_decimated_scans_total", "counter", "Halvings of a history scan's points by the budget.", static_cast<double>(ps.history_decimated_scans));
    prometheus(out, "refmap_postfilter_history_summarised_scans_total", "counter", "History scans reduced to their summary by the budget.", static_cast<double>(ps.history_summarised_scans));
  }
  prometheus(out, "refmap_clock_offset_seconds", "gauge", "Host minus sensor clock.", c.clock_offset_ms * 1e-3);
  prometheus(out, "refmap_queue_depth", "gauge", "Scans waiting in front of the Pre-Filter.", static_cast<double>(s.prefilter.queue_depth), "{stage=\"prefilter\"}");
  if (const auto snap = p.pipe->snapshot()) {
    prometheus(out, "refmap_map_version", "gauge", "Map snapshots published.", static_cast<double>(snap->version));
  }
  if (const auto checkpointer = p.checkpointer.load()) {
    const persistence::CheckpointerStats cs = checkpointer->stats();
    prometheus(out, "refmap_checkpoints_written_total", "counter", "Checkpoints written.", static_cast<double>(cs.written));
    prometheus(out, "refmap_checkpoint_failures_total", "counter", "Checkpoint writes that failed.", static_cast<double>(cs.failures));
    prometheus(out, "refmap_checkpoint_last_bytes", "gauge", "Size of the last checkpoint.", static_cast<double>(cs.last_bytes));
  }
  prometheus_latency(out, s);
  if (p.motor) {
    const motor::MotorHealth h = p.motor->health();
    prometheus(out, "refmap_motor_running", "gauge", "1 while the rig motor turns (state Running).",
               h.state == motor::MotorState::Running ? 1.0 : 0.0);
    prometheus(out, "refmap_motor_readings_total", "counter", "Motor readings published.", static_cast<double>(h.readings));
    prometheus(out, "refmap_motor_timeouts_total", "counter", "Motor requests without a reply in time.", static_cast<double>(h.timeouts));
    prometheus(out, "refmap_motor_bad_crc_total", "counter", "Motor replies with a wrong CRC.", static_cast<double>(h.bad_crc));
    prometheus(out, "refmap_motor_reconnects_total", "counter", "Motor links lost and reopened.", static_cast<double>(h.reconnects));
    prometheus(out, "refmap_motor_stalls_total", "counter", "Rig stall episodes.", static_cast<double>(h.stalls));
    prometheus(out, "refmap_motor_alerts_total", "counter", "Motor replies with the alert bit.", static_cast<double>(h.alerts));
    prometheus(out, "refmap_motor_temperature_celsius", "gauge", "Last motor temperature read (-1: none yet).",
               static_cast<double>(h.temperature_c));
  }
  if (p.pipe3d) {
    const pipeline::Pipeline3dStats st = p.pipe3d->stats();
    prometheus(out, "refmap_3d_scans_total", "counter", "Scans into the 3D stage.", static_cast<double>(st.scans_in));
    prometheus(out, "refmap_3d_scans_dropped_total", "counter", "Scans the 3D stage dropped under overload.",
               static_cast<double>(st.scans_dropped));
    prometheus(out, "refmap_3d_sweeps_total", "counter", "Sweeps filtered and inserted into the 3D map.",
               static_cast<double>(st.sweeps));
    prometheus(out, "refmap_3d_sweeps_dropped_total", "counter", "Sweeps dropped in front of the map thread.",
               static_cast<double>(st.sweeps_dropped));
    p.pipe3d->request_map_parts(pipeline::kMap3dOccupied);  // the counts, for the next scrape
    if (const auto snap = p.pipe3d->snapshot()) {
      prometheus(out, "refmap_3d_map_version", "gauge", "3D map snapshots published.", static_cast<double>(snap->version));
      prometheus(out, "refmap_3d_occupied_voxels", "gauge", "Occupied voxels of the 3D map (as of the snapshot they were counted in).",
                 static_cast<double>(snap->occupied_voxels()));
      prometheus(out, "refmap_3d_map_memory_bytes", "gauge", "Memory of the OctoMap.", static_cast<double>(snap->memory_bytes));
    }
    out << "# HELP refmap_3d_stage_latency_seconds Per-scan (assembly) or per-sweep latency of the 3D stages.\n"
           "# TYPE refmap_3d_stage_latency_seconds summary\n";
    const std::pair<const char*, const pipeline::LatencySummary*> stages[] = {
        {"assembly", &st.assembly}, {"prefilter", &st.prefilter}, {"insertion", &st.insertion}};
    for (const auto& [stage, l] : stages) {
      const std::string base = std::string("refmap_3d_stage_latency_seconds{stage=\"") + stage + "\"";
      out << base << ",quantile=\"0.5\"} " << l->median_us * 1e-6 << '\n'
          << base << ",quantile=\"0.99\"} " << l->p99_us * 1e-6 << '\n'
          << "refmap_3d_stage_latency_seconds_count{stage=\"" << stage << "\"} " << l->count << '\n';
    }
  }
  return out.str();
}

CommandReply Service::command(std::string_view name, const nlohmann::json& /*body*/) {
  Parts& p = *parts_;
  if (p.finished) {
    return {409, {{"error", "finished"},
                  {"reason", "the source ended and the pipelines are finished (--keep-serving): the final maps are served"}}};
  }
  if (name == "reset") {
    pipeline::MapEdit edit;
    edit.kind = pipeline::MapEdit::Kind::Reset;
    if (!p.pipe->submit_command(edit)) {
      return {503, {{"error", "busy"}, {"reason", "the map command queue is full; try again"}}};
    }
    spdlog::info("refmapd: map reset requested over HTTP");
    return {202, {{"accepted", "reset"}, {"reason", "a new map starts with the next scan"}}};
  }
  if (name == "save") {
    const auto checkpointer = p.checkpointer.load();  // held: a reload may replace it meanwhile
    if (!checkpointer) {
      return {409, {{"error", "no_state_dir"}, {"reason", "checkpoints need state_dir (--state-dir)"}}};
    }
    checkpointer->request_now();
    return {202, {{"accepted", "save"}, {"reason", "a checkpoint is written after the next scan"}}};
  }
  if (name == "postfilter") {
    const bool three_d = p.pipe3d && p.pipe3d->options().postfilter && p.pipe3d->options().filters;
    if (!p.postfilter && !three_d) {
      return {409, {{"error", "postfilter_off"},
                    {"reason", "the Post-Filter is off (postfilter.enabled false or --filters off)"}}};
    }
    if (p.postfilter) p.postfilter->request_run();
    if (three_d) p.pipe3d->request_postfilter();
    return {202, {{"accepted", "postfilter"}, {"reason", "the filter chain runs after the next scan"}}};
  }
  return {404, {{"error", "unknown_command"}, {"reason", "no command '" + std::string(name) + "'"}}};
}

void Service::reload() {
  Parts& p = *parts_;
  p.notifier.reloading();
  Config fresh;
  try {
    fresh = startup_config(run_.config_file, run_.assignments);
    if (run_.apply_flags) run_.apply_flags(fresh);
  } catch (const ConfigError& e) {
    spdlog::error("refmapd: reload: {} (the running configuration stays)", e.what());
    p.notifier.ready();
    return;
  }
  std::vector<std::string> applied, restart;
  for (const std::string& key : changed_keys(config_, fresh)) {
    (reloadable_key(key) ? applied : restart).push_back(key);
  }
  for (const std::string& key : applied) {
    apply_override(config_, key, config_value(fresh, key), "reload");
    if (key == "logging.level") {
      if (const auto level = systemd::parse_log_level(config_.log_level)) spdlog::set_level(*level);
    } else if (key == "checkpoint.interval_s" && p.checkpointer.load()) {
      // The checkpointer's period is fixed per thread: stop the old one (it waits for a write),
      // then publish a new one. A request that holds the old one finishes with it.
      p.checkpointer.load()->stop();
      auto fresh_checkpointer = std::make_shared<persistence::Checkpointer>(
          checkpoint_options(config_), [this] { return objects()["objects"]; },
          nlohmann::json{{"mode", to_string(config_.mode)}});
      fresh_checkpointer->start(*p.pipe);
      p.checkpointer.store(std::move(fresh_checkpointer));
    } else if (key == "watchdog.stall_limit_s") {
      p.watchdog.load()->stop();
      auto watchdog = std::make_shared<systemd::HeartbeatWatchdog>(
          p.notifier, watchdog_options(config_), [&p] { return p.stalled_for(); },
          [this] { return status_line(); });
      watchdog->start();
      p.watchdog.store(std::move(watchdog));
    }
  }
  published_.store(std::make_shared<const Config>(config_));
  reloads_.fetch_add(1, std::memory_order_relaxed);
  const auto join = [](const std::vector<std::string>& keys) {
    std::string out;
    for (const std::string& k : keys) out += (out.empty() ? "" : ", ") + k;
    return out.empty() ? std::string("none") : out;
  };
  spdlog::info("refmapd: reload: applied {}; need a restart (unchanged until then): {}", join(applied),
               join(restart));
  p.notifier.ready();
}

}  // namespace refmap::daemon
