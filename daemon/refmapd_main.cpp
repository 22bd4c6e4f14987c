// refmapd, batch form (issue 4): runs the 2D pipeline on a live scanner (e.g. refmap-sim) or a
// capture, and writes map, trajectory and run statistics when it stops (end of replay,
// --duration, --stop-on-disconnect, SIGINT/SIGTERM). See docs/refmapd.md.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include <boost/program_options.hpp>
#include <spdlog/spdlog.h>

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

}  // namespace

int main(int argc, char** argv) {
  daemon::StopSignal stop_signal;  // blocks SIGINT/SIGTERM in every thread started after it

  std::string scanner, replay, output_dir = ".", filters = "on", overload, command;
  double duration = 0.0, speed = 1.0;
  bool stop_on_disconnect = false, paced = false;
  po::options_description desc("refmapd (batch runner)");
  desc.add_options()("help,h", "this help")(
      "scanner", po::value(&scanner), "live scanner HOST:PORT (e.g. refmap-sim)")(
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
  if (scanner.empty() == replay.empty()) return fail("give exactly one of --scanner or --replay");
  if (filters != "on" && filters != "off") return fail("--filters must be on or off, not '" + filters + "'");
  if (!overload.empty() && overload != "drop" && overload != "wait") {
    return fail("--overload must be drop or wait, not '" + overload + "'");
  }
  if (duration < 0) return fail("--duration must be >= 0");

  pipeline::Pipeline2dOptions options;
  options.filters = filters == "on";
  const bool live = !scanner.empty();
  options.overload = (overload.empty() ? (live ? "drop" : "wait") : overload) == "drop"
                         ? pipeline::OverloadPolicy::DropOldest
                         : pipeline::OverloadPolicy::Backpressure;
  if (const auto problem = options.prefilter.validate()) return fail(*problem);

  nlohmann::json info = {{"source", live ? "scanner" : "replay"},
                         {"input", live ? scanner : replay},
                         {"filters", filters},
                         {"overload", options.overload == pipeline::OverloadPolicy::DropOldest ? "drop" : "wait"}};
  pipeline::Pipeline2d pipe(options);

  std::function<void()> stop_source;
  std::thread source_thread;
  if (live) {
    const auto endpoint = parse_endpoint(scanner);
    if (!endpoint) return fail("--scanner must be HOST:PORT, not '" + scanner + "'");
    scip::ClientOptions client_options;
    client_options.host = endpoint->host;
    client_options.port = endpoint->port;
    client_options.stop_on_disconnect = stop_on_disconnect;
    if (!command.empty()) {
      const auto request = scip::parse_measurement_request(command);
      if (!request) return fail("--command is not a SCIP measurement request: '" + command + "'");
      client_options.measurement = *request;
    }
    auto client = std::make_shared<scip::Client>(client_options, pipe);
    stop_source = [client] { client->stop(); };
    source_thread = std::thread([client, &stop_signal] {
      client->run();
      stop_signal.raise();
    });
    spdlog::info("refmapd: streaming from {} (filters {})", scanner, filters);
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
