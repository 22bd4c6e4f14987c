// refmapd, batch form (issue 4): runs the 2D pipeline on a live scanner (e.g. refmap-sim) or a
// capture, and writes map, trajectory and run statistics when it stops (end of replay,
// --duration, --stop-on-disconnect, SIGINT/SIGTERM). See docs/refmapd.md.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/program_options.hpp>
#include <spdlog/spdlog.h>

#include "daemon/config.hpp"
#include "daemon/run_outputs.hpp"
#include "daemon/stop_signal.hpp"
#include "drivers/scip/client.hpp"
#include "drivers/scip/replay_source.hpp"
#include "pipeline/pipeline2d.hpp"

namespace po = boost::program_options;
using namespace refmap;

namespace {

struct Endpoint {
  std::string host;
  std::uint16_t port = 0;
};

std::optional<Endpoint> parse_endpoint(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) return std::nullopt;
  try {
    const int port = std::stoi(text.substr(colon + 1));
    if (port <= 0 || port > 65535) return std::nullopt;
    return Endpoint{text.substr(0, colon), static_cast<std::uint16_t>(port)};
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

int fail(const std::string& message) {
  std::cerr << "refmapd: " << message << "\n";
  return 2;
}

// The configuration file and --set, then the dedicated flags on top (they override the file).
daemon::Config configure(const po::variables_map& vm, const std::string& scanner,
                         const std::string& filters, const std::string& overload,
                         const std::string& command) {
  std::optional<std::filesystem::path> file;
  if (vm.count("config")) file = vm["config"].as<std::string>();
  const auto sets = vm.count("set") ? vm["set"].as<std::vector<std::string>>()
                                    : std::vector<std::string>{};
  daemon::Config config = daemon::startup_config(file, sets);
  if (!scanner.empty()) {
    const auto endpoint = parse_endpoint(scanner);
    if (!endpoint) throw daemon::ConfigError("--scanner must be HOST:PORT, not '" + scanner + "'");
    daemon::apply_override(config, "scanner.host", endpoint->host, "--scanner");
    daemon::apply_override(config, "scanner.port", std::to_string(endpoint->port), "--scanner");
  }
  if (!filters.empty()) {
    if (filters != "on" && filters != "off") {
      throw daemon::ConfigError("--filters must be on or off, not '" + filters + "'");
    }
    daemon::apply_override(config, "pipeline.filters", filters == "on" ? "true" : "false",
                           "--filters");
  }
  if (!overload.empty()) {
    daemon::apply_override(config, "pipeline.overload", overload, "--overload");
  }
  if (!command.empty()) daemon::apply_override(config, "scanner.command", command, "--command");
  return config;
}

}  // namespace

int main(int argc, char** argv) {
  daemon::StopSignal stop_signal;  // blocks SIGINT/SIGTERM in every thread started after it

  std::string scanner, replay, output_dir = ".", filters, overload, command;
  double duration = 0.0, speed = 1.0;
  bool stop_on_disconnect = false, paced = false, live_from_config = false, print_config = false;
  po::options_description desc("refmapd (batch runner)");
  desc.add_options()("help,h", "this help")(
      "config", po::value<std::string>(),
      "configuration file (default: /etc/refmap/refmap.yaml if it exists, else built-in "
      "defaults; docs/configuration.md)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "KEY=VALUE: override one configuration key, e.g. prefilter2d.ransac_threshold_m=0.05 "
      "(repeatable)")(
      "print-config", po::bool_switch(&print_config), "print the effective configuration and exit")(
      "scanner", po::value(&scanner), "live scanner HOST:PORT (e.g. refmap-sim)")(
      "live", po::bool_switch(&live_from_config),
      "live scanner at scanner.host:scanner.port of the configuration")(
      "replay", po::value(&replay), "capture file (or plain SCIP byte file) to replay")(
      "output-dir", po::value(&output_dir), "where map.pgm, map.yaml, trajectory.json, run.json go")(
      "duration", po::value(&duration), "stop after this many seconds (0: until the source ends)")(
      "filters", po::value(&filters), "on: Pre-Filter; off: echo 1 unfiltered (baseline)")(
      "stop-on-disconnect", po::bool_switch(&stop_on_disconnect),
      "end the run when the scanner closes the connection")(
      "command", po::value(&command), "measurement request (default NE0000108001000)")(
      "overload", po::value(&overload),
      "drop: a stage that falls behind drops the oldest scans (live default); wait: "
      "backpressure, lossless (replay default)")(
      "paced", po::bool_switch(&paced), "replay at the recorded times (default: as fast as possible)")(
      "speed", po::value(&speed), "paced replay speed factor");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  if (vm.count("help")) {
    std::cout << desc << "\n";
    return 0;
  }
  daemon::Config config;
  try {
    config = configure(vm, scanner, filters, overload, command);
  } catch (const daemon::ConfigError& e) {
    return fail(e.what());
  }
  if (print_config) {
    std::cout << daemon::dump_config(config);
    return 0;
  }
  spdlog::set_level(spdlog::level::from_str(config.log_level));
  const bool live = !scanner.empty() || live_from_config;
  if (live == !replay.empty()) return fail("give exactly one of --scanner (or --live) or --replay");
  if (duration < 0) return fail("--duration must be >= 0");

  pipeline::Pipeline2dOptions options = config.pipeline;
  options.overload = config.overload.value_or(live ? pipeline::OverloadPolicy::DropOldest
                                                   : pipeline::OverloadPolicy::Backpressure);
  filters = options.filters ? "on" : "off";
  const std::string endpoint = config.scanner.host + ":" + std::to_string(config.scanner.port);

  nlohmann::json info = {{"source", live ? "scanner" : "replay"},
                         {"input", live ? endpoint : replay},
                         {"filters", filters},
                         {"overload", options.overload == pipeline::OverloadPolicy::DropOldest ? "drop" : "wait"}};
  pipeline::Pipeline2d pipe(options);

  std::function<void()> stop_source;
  std::thread source_thread;
  if (live) {
    scip::ClientOptions client_options = config.scanner;
    client_options.stop_on_disconnect = stop_on_disconnect;
    auto client = std::make_shared<scip::Client>(client_options, pipe);
    stop_source = [client] { client->stop(); };
    source_thread = std::thread([client, &stop_signal] {
      client->run();
      stop_signal.raise();
    });
    spdlog::info("refmapd: streaming from {} (filters {})", endpoint, filters);
  } else {
    if (!std::filesystem::exists(replay)) return fail("no such capture: " + replay);
    scip::ReplayOptions replay_options;
    replay_options.paced = paced;
    replay_options.speed = speed;
    auto source = std::make_shared<scip::ReplaySource>(replay, replay_options, pipe);
    stop_source = [source] { source->stop(); };
    source_thread = std::thread([source, &stop_signal, &info] {
      const scip::ReplayReport report = source->run();
      info["replay"] = {{"scans", report.scans}, {"parse_errors", report.parse_errors},
                        {"complete", report.complete()}, {"message", report.end_message}};
      if (!report.complete() && !report.stopped) spdlog::warn("refmapd: replay: {}", report.end_message);
      stop_signal.raise();
    });
    spdlog::info("refmapd: replaying {} (filters {})", replay, filters);
  }

  const auto reason = stop_signal.wait(duration);
  spdlog::info("refmapd: stopping ({})", reason);
  stop_source();
  source_thread.join();
  pipe.finish();
  info["stop_reason"] = reason;
  const std::string error = daemon::write_run_outputs(output_dir, pipe, info);
  if (!error.empty()) return fail(error);
  const auto stats = pipe.stats();
  spdlog::info("refmapd: {} scans processed, {} dropped, {} rejected registrations; outputs in {}",
               stats.slam.processed, stats.dropped_total(), stats.rejected_registrations, output_dir);
  return 0;
}
