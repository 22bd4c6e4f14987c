// refmap-capture: records a scanner's wire traffic (handshake and scans) to a capture file
// (drivers/scip/capture.hpp) until SIGINT/SIGTERM or for --duration seconds.

#include <boost/program_options.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "daemon/stop_signal.hpp"
#include "drivers/scip/capture.hpp"
#include "drivers/scip/client.hpp"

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

}  // namespace

int main(int argc, char** argv) {
  ClientOptions options;
  std::string scanner, command = "NE0000108001000", output;
  double duration_s = 0;
  unsigned port = options.port;
  po::options_description desc("refmap-capture: record a UTM-30LX-EW session to a capture file");
  desc.add_options()("help,h", "this help")(
      "host", po::value(&options.host)->default_value(options.host), "scanner address")(
      "port", po::value(&port)->default_value(port), "scanner TCP port")(
      "scanner", po::value(&scanner), "HOST:PORT (instead of --host/--port)")(
      "command", po::value(&command)->default_value(command), "measurement request")(
      "duration", po::value(&duration_s)->default_value(0), "seconds to record (0: until signal)")(
      "output,o", po::value(&output)->required(), "capture file to write")(
      "no-time-sync", "skip TM0/TM1/TM2 clock synchronisation")(
      "stop-on-disconnect", "end the recording when the scanner closes the connection");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    if (vm.count("help")) {
      std::cout << desc << "\n";
      return 0;
    }
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "refmap-capture: " << e.what() << "\n" << desc << "\n";
    return 2;
  }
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
