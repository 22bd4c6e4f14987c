// What an operator asks of a running Service: the HTTP commands (POST /api/v1/reset, /save,
// /postfilter; the server's thread) and SIGHUP's reload of the configuration (the main thread).
#include <spdlog/spdlog.h>

#include <string>
#include <vector>

#include "daemon/service.hpp"
#include "daemon/service_parts.hpp"
#include "daemon/systemd/logging.hpp"

namespace refmap::daemon {

namespace {

// "a, b, c", or "none".
std::string join_keys(const std::vector<std::string>& keys) {
  std::string out;
  for (const std::string& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out.empty() ? std::string("none") : out;
}

}  // namespace

CommandReply Service::command(std::string_view name, const nlohmann::json& /*body*/) {
  ServiceParts& p = *parts_;
  if (p.finished) {
    return {409,
            {{"error", "finished"},
             {"reason",
              "the source ended and the pipelines are finished (--keep-serving): the final maps "
              "are served"}}};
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
      return {409,
              {{"error", "no_state_dir"}, {"reason", "checkpoints need state_dir (--state-dir)"}}};
    }
    checkpointer->request_now();
    return {202, {{"accepted", "save"}, {"reason", "a checkpoint is written after the next scan"}}};
  }
  if (name == "postfilter") {
    const bool three_d = p.pipe3d && p.pipe3d->options().postfilter && p.pipe3d->options().filters;
    if (!p.postfilter && !three_d) {
      return {409,
              {{"error", "postfilter_off"},
               {"reason", "the Post-Filter is off (postfilter.enabled false or --filters off)"}}};
    }
    if (p.postfilter) p.postfilter->request_run();
    if (three_d) p.pipe3d->request_postfilter();
    return {202,
            {{"accepted", "postfilter"}, {"reason", "the filter chain runs after the next scan"}}};
  }
  return {404,
          {{"error", "unknown_command"}, {"reason", "no command '" + std::string(name) + "'"}}};
}

void Service::reload() {
  ServiceParts& p = *parts_;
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
      p.start_checkpointer(config_, [this] { return objects()["objects"]; });
    } else if (key == "watchdog.stall_limit_s") {
      p.watchdog.load()->stop();
      p.start_watchdog(config_, [this] { return status_line(); });
    }
  }
  published_.store(std::make_shared<const Config>(config_));
  reloads_.fetch_add(1, std::memory_order_relaxed);
  spdlog::info("refmapd: reload: applied {}; need a restart (unchanged until then): {}",
               join_keys(applied), join_keys(restart));
  p.notifier.ready();
}

}  // namespace refmap::daemon
