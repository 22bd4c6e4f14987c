#include "daemon/service_parts.hpp"

#include <utility>

namespace refmap::daemon {

namespace {

persistence::CheckpointOptions checkpoint_options(const Config& c) {
  persistence::CheckpointOptions o;
  o.directory = c.state_dir;
  o.interval_s = c.checkpoint.interval_s;
  o.resume = c.checkpoint.resume;
  return o;
}

systemd::WatchdogOptions watchdog_options(const Config& c) {
  systemd::WatchdogOptions o;
  o.stall_limit = std::chrono::milliseconds(static_cast<std::int64_t>(c.watchdog_stall_s * 1000.0));
  return o;
}

}  // namespace

void ServiceParts::start_checkpointer(const Config& config,
                                      persistence::Checkpointer::ObjectsProvider objects) {
  auto fresh =
      std::make_shared<persistence::Checkpointer>(checkpoint_options(config), std::move(objects),
                                                  nlohmann::json{{"mode", to_string(config.mode)}});
  fresh->start(*pipe);
  checkpointer.store(std::move(fresh));
}

void ServiceParts::start_watchdog(const Config& config,
                                  systemd::HeartbeatWatchdog::StatusText status_line) {
  auto fresh = std::make_shared<systemd::HeartbeatWatchdog>(
      notifier, watchdog_options(config), [this] { return stalled_for(); }, std::move(status_line));
  fresh->start();
  watchdog.store(std::move(fresh));
}

}  // namespace refmap::daemon
