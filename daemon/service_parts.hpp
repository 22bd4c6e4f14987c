// Everything a running Service owns (daemon/service.hpp), shared by the service_*.cpp
// translation units that build, supervise, report on and finish it. Not for other users.
//
// Declaration order is destruction order in reverse: the recorder outlives the source, the motor
// goes before the source, the 3D stage before the motor it reads, the MCAP recorder after the
// server writing to it.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "daemon/config.hpp"
#include "daemon/http/api_server.hpp"
#include "daemon/http/mcap_recorder.hpp"
#include "daemon/live_feed.hpp"
#include "daemon/persistence/checkpointer.hpp"
#include "daemon/persistence/session_recorder.hpp"
#include "daemon/scan_source.hpp"
#include "daemon/systemd/heartbeat_watchdog.hpp"
#include "daemon/systemd/service_notifier.hpp"
#include "daemon/track_log.hpp"
#include "drivers/motor/dynamixel_motor.hpp"
#include "pipeline/observer_fanout.hpp"
#include "pipeline/postfilter/map_updater.hpp"
#include "pipeline/postfilter/postfilter_stage.hpp"

namespace refmap::daemon {

struct ServiceParts {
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
  std::unique_ptr<persistence::SessionRecorder> recorder;  // with record: true; outlives source
  std::unique_ptr<ScanSource> source;
  ReplayScanSource* replay = nullptr;  // when mode replay
  // Issue 7, with rig.enabled. Declared after the source, so destroyed before it: the motor's
  // torque-off still reaches refmap-sim's pty; the 3D stage goes before the motor it reads.
  std::atomic<std::uint64_t> objects3d_changes{0};  // the 3D objects changed this often
  std::unique_ptr<motor::RotatingRigMotor> motor;   // rig.angle_source: motor
  std::unique_ptr<pipeline::Pipeline3d> pipe3d;
  std::thread source_thread;
  std::atomic<bool> source_ended{false};
  std::atomic<bool> finished{false};  // the pipelines finished and the outputs written
  std::unique_ptr<http::foxglove::McapRecorder> mcap;  // --record-mcap; outlives the server
  std::unique_ptr<http::ApiServer> server;
  systemd::ServiceNotifier notifier;
  std::atomic<std::shared_ptr<systemd::HeartbeatWatchdog>> watchdog;  // replaced by SIGHUP
  std::string scene;                                                  // mode sim
  std::filesystem::path motor_pty;  // mode sim with the motor: refmap-sim's emulated servo

  // The busiest stage of both pipelines (the systemd watchdog's probe).
  std::chrono::nanoseconds stalled_for() const {
    const auto two = pipe->stalled_for();
    return pipe3d ? std::max(two, pipe3d->stalled_for()) : two;
  }

  // Starts a checkpointer on the 2D pipeline with `config`'s period and publishes it (at start
  // and when SIGHUP changes the period; the caller stops the previous one first).
  void start_checkpointer(const Config& config, persistence::Checkpointer::ObjectsProvider objects);
  // Likewise the systemd watchdog, with `config`'s stall limit.
  void start_watchdog(const Config& config, systemd::HeartbeatWatchdog::StatusText status_line);
};

inline double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace refmap::daemon
