// TCP front end of refmap-sim: serves one SCIP 2.0 client at a time like the UTM-30LX-EW's
// Ethernet port, paces scans on a steady timer, injects faults (docs/simulator.md).
#pragma once

#include <boost/asio/io_context.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "tools/sim/faults.hpp"
#include "tools/sim/sensor_state.hpp"

namespace refmap::sim {

// Where the sensor clock comes from (docs/simulator.md, "Timing and determinism").
enum class ClockMode : std::uint8_t {
  scene,  // advances 25 ms per scan period only: byte-identical runs (default)
  host,   // also follows the host steady clock x speed between scans (not reproducible)
};

struct ServerConfig {
  std::string address = "127.0.0.1";
  std::uint16_t port = 10940;  // 0: any free port (see Server::port())
  double speed = 1.0;          // scene seconds per host second; 0 = as fast as the socket takes
  ClockMode clock = ClockMode::scene;
  SensorConfig sensor;
  FaultConfig faults;
  std::function<void(std::string_view)> log;  // one line per event; may be empty
};

struct ServerCounters {
  std::uint64_t sessions = 0;
  std::uint64_t rejected = 0;  // second concurrent connections
  std::uint64_t requests = 0;
  std::uint64_t scans_sent = 0;
  std::uint64_t bytes_sent = 0;
  FaultCounters faults;
};

class Server {
 public:
  // Binds and listens at once (throws boost::system::system_error if it cannot).
  Server(boost::asio::io_context& io, ScanRenderer& renderer, ServerConfig config);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const;  // the bound port
  // Stops accepting and closes the session; the io_context runs out of work.
  void stop();
  // --once: the trajectory ended and the session was closed.
  bool finished() const;
  // Called once when finished() turns true (e.g. to stop the io_context).
  void on_finished(std::function<void()> callback);
  // Read from the io_context's thread, or after it stopped.
  const ServerCounters& counters() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace refmap::sim
