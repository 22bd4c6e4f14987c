// refmapd: the mapping daemon. Parses the command line into a Config (file, --set, then the
// dedicated flags), configures logging and runs the Service. See docs/refmapd.md.
#include <spdlog/spdlog.h>

#include <boost/program_options.hpp>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/output_files.hpp"
#include "daemon/run_outputs.hpp"
#include "daemon/scan_source.hpp"
#include "daemon/service.hpp"
#include "daemon/stop_signal.hpp"
#include "daemon/systemd/logging.hpp"
#include "version/build_info.hpp"

namespace po = boost::program_options;
using namespace refmap;

namespace {

struct Endpoint {
  std::string host;
  std::uint16_t port = 0;
};

// HOST:PORT; `allow_zero` for listen addresses (port 0: any). [v6]:port for IPv6 literals.
std::optional<Endpoint> parse_endpoint(const std::string& text, bool allow_zero) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) return std::nullopt;
  std::string host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  try {
    std::size_t used = 0;
    const int port = std::stoi(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1 || port < (allow_zero ? 0 : 1) || port > 65535) return std::nullopt;
    return Endpoint{host, static_cast<std::uint16_t>(port)};
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

int fail(const std::string& message) {
  std::cerr << "refmapd: " << message << "\n";
  return 2;
}

// The dedicated flags, applied over the file and --set (also again on SIGHUP).
struct Flags {
  std::string mode, scanner, replay, http, filters, overload, command, scene, state_dir;
  bool live = false, paced = false, loop = false;
  std::optional<double> speed;

  void apply(daemon::Config& config) const {
    using daemon::apply_override;
    int sources = 0;
    if (!scanner.empty() || live) {
      ++sources;
      apply_override(config, "mode", "scanner", !scanner.empty() ? "--scanner" : "--live");
    }
    if (!replay.empty()) {
      ++sources;
      apply_override(config, "mode", "replay", "--replay");
      apply_override(config, "replay.file", replay, "--replay");
    }
    if (sources > 1) throw daemon::ConfigError("give one of --scanner (or --live) and --replay");
    if (!mode.empty()) {
      if (sources > 0 && mode != daemon::config_value(config, "mode")) {
        throw daemon::ConfigError("--mode " + mode + " contradicts the source flag given");
      }
      apply_override(config, "mode", mode, "--mode");
    }
    if (!scanner.empty()) {
      const auto endpoint = parse_endpoint(scanner, false);
      if (!endpoint) throw daemon::ConfigError("--scanner must be HOST:PORT, not '" + scanner + "'");
      apply_override(config, "scanner.host", endpoint->host, "--scanner");
      apply_override(config, "scanner.port", std::to_string(endpoint->port), "--scanner");
    }
    if (!http.empty()) {
      if (http == "off") {
        apply_override(config, "http.enabled", "false", "--http");
      } else {
        const auto endpoint = parse_endpoint(http, true);
        if (!endpoint) throw daemon::ConfigError("--http must be ADDR:PORT or off, not '" + http + "'");
        apply_override(config, "http.enabled", "true", "--http");
        apply_override(config, "http.address", endpoint->host, "--http");
        apply_override(config, "http.port", std::to_string(endpoint->port), "--http");
      }
    }
    if (!filters.empty()) {
      if (filters != "on" && filters != "off") {
        throw daemon::ConfigError("--filters must be on or off, not '" + filters + "'");
      }
      apply_override(config, "pipeline.filters", filters == "on" ? "true" : "false", "--filters");
    }
    if (!overload.empty()) apply_override(config, "pipeline.overload", overload, "--overload");
    if (!command.empty()) apply_override(config, "scanner.command", command, "--command");
    if (!scene.empty()) apply_override(config, "sim.scene", scene, "--scene");
    if (!state_dir.empty()) apply_override(config, "state_dir", state_dir, "--state-dir");
    if (paced) apply_override(config, "replay.paced", "true", "--paced");
    if (loop) {
      apply_override(config, "replay.loop", "true", "--loop");
      apply_override(config, "sim.loop", "true", "--loop");
    }
    if (speed) {
      std::ostringstream text;
      text << *speed;
      apply_override(config, "replay.speed", text.str(), "--speed");
      apply_override(config, "sim.speed", text.str(), "--speed");
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  // First: blocks SIGINT/SIGTERM/SIGHUP in every thread started after it.
  daemon::StopSignal signals(/*reload_on_hup=*/true);

  Flags flags;
  daemon::RunOptions run;
  std::string output_dir;
  std::string record_mcap;
  double speed = 0.0;
  bool print_config = false;
  po::options_description desc(
      "refmapd: laser mapping daemon (docs/refmapd.md)\n"
      "  refmapd --mode sim                      map refmap-sim's corridor-glass scene\n"
      "  refmapd --config FILE                   as configured (the systemd unit)\n"
      "  refmapd --replay CAPTURE --output-dir D a batch run over a capture\n\nOptions");
  desc.add_options()("help,h", "this help")("version", "print the version and build, then exit")(
      "config", po::value<std::string>(),
      "configuration file (default: /etc/refmap/refmap.yaml if it exists, else built-in "
      "defaults; docs/configuration.md)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "KEY=VALUE: override one configuration key, e.g. prefilter2d.ransac_threshold_m=0.05 "
      "(repeatable)")("print-config", po::bool_switch(&print_config),
                      "print the effective configuration and exit")(
      "mode", po::value(&flags.mode), "scanner | replay | sim (key mode)")(
      "http", po::value(&flags.http),
      "ADDR:PORT of the live map server (port 0: any), or off (keys http.*)")(
      "state-dir", po::value(&flags.state_dir), "checkpoints and recordings (key state_dir)")(
      "scanner", po::value(&flags.scanner), "live scanner HOST:PORT (implies --mode scanner)")(
      "live", po::bool_switch(&flags.live),
      "live scanner at scanner.host:scanner.port of the configuration")(
      "replay", po::value(&flags.replay), "capture file (or plain SCIP byte file) to replay")(
      "scene", po::value(&flags.scene), "mode sim: a bundled scene name or a scene file")(
      "output-dir", po::value(&output_dir),
      "at the end, write map.pgm, map.yaml, trajectory.json, run.json here")(
      "duration", po::value(&run.duration_s),
      "stop after this many seconds (0: until the source ends)")(
      "record-mcap", po::value(&record_mcap),
      "record the Foxglove channels (map, scans, poses, objects, 3D) into this MCAP file")(
      "keep-serving", po::bool_switch(&run.keep_serving),
      "when the source ends, keep serving the map until SIGINT/SIGTERM")(
      "filters", po::value(&flags.filters), "on: Pre-Filter; off: echo 1 unfiltered (baseline)")(
      "stop-on-disconnect", po::bool_switch(&run.stop_on_disconnect),
      "end the run when the scanner closes the connection")(
      "command", po::value(&flags.command), "measurement request (default NE0000108001000)")(
      "overload", po::value(&flags.overload),
      "drop: a stage that falls behind drops the oldest scans (live default); wait: "
      "backpressure, lossless (replay default)")(
      "paced", po::bool_switch(&flags.paced),
      "replay at the recorded times (default: as fast as possible)")(
      "loop", po::bool_switch(&flags.loop), "replay / sim: start again at the end")(
      "speed", po::value(&speed), "paced replay / sim speed factor");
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
  if (vm.count("version")) {
    std::cout << refmap::build::version_line("refmapd") << '\n';
    return 0;
  }
  if (vm.count("speed")) flags.speed = speed;
  if (run.duration_s < 0) return fail("--duration must be >= 0");
  if (vm.count("config")) run.config_file = vm["config"].as<std::string>();
  if (vm.count("set")) run.assignments = vm["set"].as<std::vector<std::string>>();
  run.apply_flags = [flags](daemon::Config& c) { flags.apply(c); };
  run.output_dir = output_dir;
  run.record_mcap = record_mcap;
  for (int i = 1; i < argc; ++i) run.flags_summary += (i > 1 ? " " : "") + std::string(argv[i]);

  daemon::Config config;
  try {
    config = daemon::startup_config(run.config_file, run.assignments);
    run.apply_flags(config);
  } catch (const daemon::ConfigError& e) {
    return fail(e.what());
  }
  if (print_config) {
    std::cout << daemon::dump_config(config);
    return 0;
  }
  if (const auto problem = daemon::exposure_problem(config)) return fail(*problem);
  // Whatever would end the run with nothing to show is found before the source starts.
  if (config.mode == daemon::Mode::Replay && !config.replay.file.empty()) {
    if (const std::string problem = daemon::check_replay_input(config.replay.file); !problem.empty()) {
      return fail(problem);
    }
  }
  if (!run.output_dir.empty()) {
    const std::uint64_t need = daemon::output_bytes_bound(config.pipeline.slam.grid, config.rig_enabled);
    if (const std::string problem = daemon::check_output_directory(run.output_dir, need); !problem.empty()) {
      return fail(problem);
    }
  }
  if (const std::string error = systemd::configure_logging(config.log_level, config.log_target);
      !error.empty()) {
    return fail(error);
  }

  daemon::Service service(std::move(config), std::move(run));
  return service.run(signals);
}
