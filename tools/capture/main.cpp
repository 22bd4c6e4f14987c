// refmap-capture: records a scanner's wire traffic (handshake and scans) to a capture file
// (drivers/scip/capture.hpp) until SIGINT/SIGTERM or for --duration seconds; with
// --from-ubh FILE.ubh OUT.refcap, converts a UrgBenri recording to a capture instead; with
// --to-mcap OUT.mcap FILE.refcap, converts a capture to an MCAP file with refmapd's Foxglove
// scan channels (tools/capture/refcap_to_mcap.hpp).

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "daemon/progress/terminal_progress.hpp"
#include "daemon/stop_signal.hpp"
#include "drivers/scip/capture.hpp"
#include "drivers/scip/client.hpp"
#include "drivers/ubh/ubh_file.hpp"
#include "drivers/ubh/ubh_to_scip.hpp"
#include "tools/capture/refcap_to_mcap.hpp"
#include "version/build_info.hpp"

namespace {

namespace po = boost::program_options;
using namespace refmap::scip;

class ProgressSink : public ScanSink {
 public:
  void on_scan(const TimedScan& /*scan*/) override {}
  void on_link(LinkState state) override { spdlog::info("link {}", to_string(state)); }
};

// "host:port" or "host".
bool split_scanner(const std::string& text, std::string& host, std::uint16_t& port) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) {
    host = text;
    return !host.empty();
  }
  host = text.substr(0, colon);
  try {
    const unsigned long p = std::stoul(text.substr(colon + 1));
    if (p == 0 || p > 65535) return false;
    port = static_cast<std::uint16_t>(p);
  } catch (const std::exception&) {
    return false;
  }
  return !host.empty();
}

// --from-ubh: writes the SCIP session a UrgBenri recording converts to (drivers/ubh).
int convert_ubh(const std::string& input, const std::string& output) {
  std::string error;
  const auto recording = refmap::ubh::read_ubh_file(input, &error);
  if (!recording) {
    std::cerr << "refmap-capture: " << error << "\n";
    return 1;
  }
  for (const auto& issue : recording->issues)
    spdlog::warn("{}:{}: {}", input, issue.line, issue.message);
  refmap::ubh::ScipSession session;
  try {
    session = refmap::ubh::to_scip_session(*recording);
  } catch (const std::invalid_argument& e) {
    std::cerr << "refmap-capture: " << input << ": " << e.what() << "\n";
    return 1;
  }
  try {
    CaptureWriter writer(output, session.header);
    for (const auto& r : session.records) writer.write_record(r.type, r.host_time_ns, r.payload);
    writer.close();
    if (!writer.good()) {
      std::cerr << "refmap-capture: writing " << output << " failed: " << writer.error() << "\n";
      return 1;
    }
    spdlog::info("{}: {} scans ({} damaged lines, {} scans skipped) -> {} ({} bytes)", input,
                 recording->scans.size(), recording->corrupt_lines, recording->skipped_scans,
                 output, writer.bytes_written());
  } catch (const std::exception& e) {
    std::cerr << "refmap-capture: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

// --to-mcap: the capture's scans as Foxglove's LaserScan messages in an MCAP file.
int convert_to_mcap(const std::string& capture, const std::string& mcap) {
  // On a terminal: bytes of the capture converted, scans per second, time left (docs/tools.md).
  namespace progress = refmap::daemon::progress;
  std::error_code ec;
  const auto size = std::filesystem::file_size(capture, ec);
  progress::TerminalProgress line("to-mcap", progress::ProgressUnit::Bytes,
                                  ec ? 0.0 : static_cast<double>(size));
  progress::ProgressState last;
  const refmap::capture::McapConversion c =
      refmap::capture::refcap_to_mcap(capture, mcap, [&](std::uint64_t bytes, std::uint64_t scans) {
        last = {static_cast<double>(bytes), scans};
        line.update(last);
      });
  const bool whole = c.error.empty() && !ec;
  line.finish(whole ? progress::ProgressState{static_cast<double>(size), c.scans} : last);
  if (!c.damage.empty()) spdlog::warn("{}: {}", capture, c.damage);
  if (!c.error.empty()) {
    std::cerr << "refmap-capture: " << c.error << "\n";
    return 1;
  }
  spdlog::info("{}: {} scans ({} parse errors) -> {} ({} messages)", capture, c.scans,
               c.parse_errors, mcap, c.messages);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ClientOptions options;
  std::string scanner, command = "NE0000108001000", output, from_ubh, to_mcap;
  double duration_s = 0;
  unsigned port = options.port;
  po::options_description desc("refmap-capture: record a UTM-30LX-EW session to a capture file");
  desc.add_options()("help,h", "this help")("version", "print the version and build, then exit")(
      "host", po::value(&options.host)->default_value(options.host), "scanner address")(
      "port", po::value(&port)->default_value(port), "scanner TCP port")(
      "scanner", po::value(&scanner), "HOST:PORT (instead of --host/--port)")(
      "command", po::value(&command)->default_value(command), "measurement request")(
      "duration", po::value(&duration_s)->default_value(0), "seconds to record (0: until signal)")(
      "output,o", po::value(&output), "capture file to write (also the last positional argument)")(
      "from-ubh", po::value(&from_ubh),
      "convert this UrgBenri .ubh recording to the capture file instead of recording")(
      "to-mcap", po::value(&to_mcap),
      "convert the capture file (a .refcap) to this MCAP file (Foxglove's scan channels) instead "
      "of recording")("no-time-sync", "skip TM0/TM1/TM2 clock synchronisation")(
      "stop-on-disconnect", "end the recording when the scanner closes the connection");
  po::variables_map vm;
  try {
    po::options_description all;
    all.add(desc).add_options()("output-file", po::value<std::string>(), "");
    po::positional_options_description positional;
    positional.add("output-file", 1);
    po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), vm);
    if (vm.count("help")) {
      std::cout << desc << "\n";
      return 0;
    }
    if (vm.count("version")) {
      std::cout << refmap::build::version_line("refmap-capture") << '\n';
      return 0;
    }
    po::notify(vm);
    if (vm.count("output-file")) {
      if (!output.empty()) throw po::error("the output is given twice (-o and positional)");
      output = vm["output-file"].as<std::string>();
    }
    if (output.empty()) {
      throw po::error(to_mcap.empty()
                          ? "no capture file to write (-o FILE or OUT)"
                          : "no capture file to convert (--to-mcap OUT.mcap FILE.refcap)");
    }
  } catch (const std::exception& e) {
    std::cerr << "refmap-capture: " << e.what() << "\n" << desc << "\n";
    return 2;
  }
  if (!from_ubh.empty() && !to_mcap.empty()) {
    std::cerr << "refmap-capture: --from-ubh and --to-mcap exclude each other\n";
    return 2;
  }
  if (!from_ubh.empty()) return convert_ubh(from_ubh, output);
  if (!to_mcap.empty()) return convert_to_mcap(output, to_mcap);
  if (port == 0 || port > 65535) {
    std::cerr << "refmap-capture: --port out of range\n";
    return 2;
  }
  options.port = static_cast<std::uint16_t>(port);
  if (!scanner.empty() && !split_scanner(scanner, options.host, options.port)) {
    std::cerr << "refmap-capture: --scanner must be HOST:PORT, got '" << scanner << "'\n";
    return 2;
  }
  const auto request = parse_measurement_request(command);
  if (!request) {
    std::cerr << "refmap-capture: --command '" << command << "' is not a measurement request\n";
    return 2;
  }
  options.measurement = *request;
  options.time_sync = vm.count("no-time-sync") == 0;
  options.stop_on_disconnect = vm.count("stop-on-disconnect") > 0;
  if (duration_s < 0) {
    std::cerr << "refmap-capture: --duration must be >= 0\n";
    return 2;
  }

  // Blocks SIGINT/SIGTERM before any other thread starts, so only wait() below takes them.
  refmap::daemon::StopSignal stop_signal;

  std::optional<CaptureWriter> writer;
  try {
    writer.emplace(output);
  } catch (const std::exception& e) {
    std::cerr << "refmap-capture: " << e.what() << "\n";
    return 1;
  }
  ProgressSink sink;
  std::optional<Client> client;
  try {
    client.emplace(options, sink, &*writer);
  } catch (const std::exception& e) {
    std::cerr << "refmap-capture: " << e.what() << "\n";
    return 2;
  }
  spdlog::info("recording {}:{} ({}) to {}", options.host, options.port, command, output);
  std::thread runner([&] {
    client->run();
    stop_signal.raise();  // a finite request completed, or the scanner closed the link
  });
  stop_signal.wait(duration_s);
  client->stop();
  runner.join();
  writer->close();

  const ClientCounters& c = client->counters();
  spdlog::info("{} scans, {} bytes, {} check errors, {} dropped, {} reconnects, {} stalls; wrote {} bytes",
               c.scans.load(), c.bytes.load(), c.check_errors.load(), c.dropped_scans.load(),
               c.reconnects.load(), c.stalls.load(), writer->bytes_written());
  if (!writer->good()) {
    std::cerr << "refmap-capture: writing " << output << " failed: " << writer->error() << "\n";
    return 1;
  }
  return 0;
}
