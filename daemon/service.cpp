// The run of a Service: its parts started in order, the main thread's supervision (stop,
// reload, scan rate, duration, readiness) and the shutdown. The parts are built by
// service_build.cpp, reported on by service_status.cpp and service_metrics.cpp, controlled by
// service_control.cpp and finished by service_finish.cpp.
#include "daemon/service.hpp"

#include <spdlog/spdlog.h>

#include <optional>
#include <thread>

#include "daemon/progress_report.hpp"
#include "daemon/service_build.hpp"
#include "daemon/service_parts.hpp"

namespace refmap::daemon {

Service::Service(Config config, RunOptions run)
    : config_(std::move(config)),
      run_(std::move(run)),
      started_(std::chrono::steady_clock::now()) {}

Service::~Service() = default;

int Service::run(StopSignal& signals) {
  published_.store(std::make_shared<const Config>(config_));
  parts_ = std::make_unique<ServiceParts>();
  ServiceParts& p = *parts_;
  const pipeline::Pipeline2dOptions options = pipeline_options(config_);
  add_observers(p, config_, options);
  try {
    build_parts(p, config_, run_, options);
  } catch (const std::exception& e) {
    spdlog::error("refmapd: {}", e.what());
    return 1;
  }
  if (!start_server()) return 1;
  if (!config_.state_dir.empty()) {
    p.start_checkpointer(config_, [this] { return objects()["objects"]; });
  }

  running_ = true;
  p.source_thread = std::thread([this, &p, &signals] {
    p.source->run();
    p.source_ended = true;
    if (!run_.keep_serving) signals.raise();
  });
  spdlog::info("refmapd: mode {}: {} (filters {})", to_string(config_.mode), p.source->input(),
               options.filters ? "on" : "off");
  p.start_watchdog(config_, [this] { return status_line(); });

  std::string reason;
  int code = supervise(signals, options, reason);
  spdlog::info("refmapd: stopping ({})", reason);
  p.notifier.stopping();
  if (!p.finished) code = finish_run(reason, options);
  const auto stats = p.pipe->stats();
  spdlog::info(
      "refmapd: {} scans processed, {} dropped, {} rejected registrations{}", stats.slam.processed,
      stats.dropped_total(), stats.rejected_registrations,
      run_.output_dir.empty() || outputs_failed_ ? "" : "; outputs in " + run_.output_dir.string());
  if (p.server) p.server->stop();
  p.watchdog.load()->stop();
  return code;
}

bool Service::start_server() {
  ServiceParts& p = *parts_;
  if (!run_.record_mcap.empty() && !config_.http.enabled) {
    spdlog::error(
        "refmapd: --record-mcap records what the map server publishes: it needs the server (not "
        "--http off)");
    return false;
  }
  if (!config_.http.enabled) return true;
  p.server = std::make_unique<http::ApiServer>(to_http_options(config_.http), *this, &p.feed,
                                               &p.pipe->trajectory_log());
  if (!run_.record_mcap.empty()) {
    p.mcap = std::make_unique<http::foxglove::McapRecorder>(run_.record_mcap, p.pipe3d != nullptr,
                                                            "refmapd");
    if (!p.mcap->error().empty()) {
      spdlog::error("refmapd: --record-mcap: {}", p.mcap->error());
      return false;
    }
    p.server->record_to(p.mcap.get());
  }
  if (const std::string error = p.server->start(); !error.empty()) {
    spdlog::error("refmapd: http: {}", error);
    return false;
  }
  const std::string base =
      "http://" + config_.http.address + ":" + std::to_string(p.server->port());
  spdlog::info("refmapd: serving {}/api/v1/map.png, {}/api/v1/status, live: ws://{}:{}/api/v1/live",
               base, base, config_.http.address, p.server->port());
  return true;
}

int Service::supervise(StopSignal& signals, const pipeline::Pipeline2dOptions& options,
                       std::string& reason) {
  ServiceParts& p = *parts_;
  // On a terminal, the replay's progress line until the source ends (docs/refmapd.md).
  std::optional<ReplayProgress> replay_progress;
  if (p.replay) replay_progress.emplace(*p.replay, config_.replay.loop);
  rate_time_ = std::chrono::steady_clock::now();
  bool ready = false;
  int code = 0;
  for (;;) {
    const StopSignal::Event event = signals.wait_event(0.25);
    sample_rate();
    if (replay_progress) p.source_ended ? replay_progress->finish() : replay_progress->update();
    if (run_.keep_serving && p.source_ended && !p.finished) {
      spdlog::info(
          "refmapd: the source ended: finishing the pipelines, then serving the final maps until "
          "a signal");
      code = finish_run("source ended", options);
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
  return code;
}

void Service::sample_rate() {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - rate_time_).count();
  if (dt < 1.0) return;
  // With 3D on the 2D pipeline sees only the near-horizontal scans: count what the source sends.
  const std::uint64_t scans =
      parts_->pipe3d ? parts_->pipe3d->stats().scans_in : parts_->pipe->stats().scans_in;
  scan_rate_hz_.store(static_cast<double>(scans - rate_scans_) / dt, std::memory_order_relaxed);
  rate_scans_ = scans;
  rate_time_ = now;
}

}  // namespace refmap::daemon
