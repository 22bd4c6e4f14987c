// The live map server (docs/api.md): HTTP/1.1 and WebSocket (Boost.Beast) on a thread of its
// own. It reads the daemon through ApiBackend (published snapshots and atomics), drains the
// LiveFeed and follows the TrajectoryLog on its own timer, and never makes the pipeline wait:
// everything it does happens on its single-threaded io_context.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "daemon/api_backend.hpp"
#include "daemon/http/http_counters.hpp"
#include "daemon/http/http_options.hpp"
#include "daemon/live_feed.hpp"
#include "pipeline/trajectory_log.hpp"

namespace refmap::daemon::http {

namespace foxglove {
class MessageSink;
}

class ApiServer {
 public:
  // `feed` and `trajectory` may be null (no scans / no poses to serve); whatever is given must
  // outlive the server. The server is the single consumer of `feed`.
  ApiServer(HttpOptions options, ApiBackend& backend, LiveFeed* feed,
            const pipeline::TrajectoryLog* trajectory);
  ~ApiServer();  // stop()
  ApiServer(const ApiServer&) = delete;
  ApiServer& operator=(const ApiServer&) = delete;

  // Validates the options, binds and listens, then serves on the server thread. Empty on
  // success, else why not (bad option, address in use, ...). Once per object.
  [[nodiscard]] std::string start();
  // The bound port (the chosen one when options.port was 0); 0 before start().
  std::uint16_t port() const;
  // Closes the listener and every connection (WebSocket clients get 1001 "going away" when
  // they can take it) and joins the thread. Idempotent; any thread but the server's.
  void stop();

  // Issue 17: every Foxglove message (docs/foxglove.md) also goes to `sink`, unpaced (an MCAP
  // recording). Before start() only; `sink` must outlive the server or finish_recording().
  void record_to(foxglove::MessageSink* sink);
  // The final state (map, trajectory, objects, 3D map) to the sink, which is then detached. Done
  // on the server thread; waits for it. Any thread but the server's.
  void finish_recording();

  const HttpCounters& counters() const;
  const HttpOptions& options() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace refmap::daemon::http
