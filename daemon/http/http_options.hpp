// Options of the live map server (docs/api.md). Plain values with defaults; the daemon's
// configuration fills them in. validate() names the first bad field and its allowed range.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace refmap::daemon::http {

struct HttpOptions {
  std::string address = "127.0.0.1";  // listen address (IPv4 or IPv6 literal)
  std::uint16_t port = 8080;           // 0: any free port (ApiServer::port() tells which)
  std::string token;                   // bearer token for POST commands; empty: none required
  // Browser origins ("http://host:port") whose pages may send state-changing requests and read
  // responses (CORS). A POST carrying any other Origin header is refused with 403, even on
  // loopback: a page open on the robot must not reset its map. Empty: no browser origin.
  std::vector<std::string> allowed_origins;

  std::uint32_t max_header_bytes = 8192;  // request line + headers, beyond: 431   [512, 1 MiB]
  std::uint64_t max_body_bytes = 65536;   // request body, beyond: 413             [0, 64 MiB]
  int max_connections = 64;  // open HTTP + WebSocket connections, beyond: 503  [1, 100000]
  // Open HTTP + WebSocket connections from one client address; beyond: closed at accept with a
  // best-effort 503, so one client can never hold every slot.                      [1, 100000]
  int max_connections_per_address = 16;
  // A request's line and headers must arrive within this long of the connection's start (or, on
  // a kept-alive connection, of its first byte): a client that opens and says nothing, or
  // trickles, gives its slot back quickly.                                           (0, 600]
  double request_head_timeout_s = 5.0;
  double rate_limit_per_s = 50.0;  // requests per second per client IP (token bucket refill), 0: off
  double rate_limit_burst = 100.0;  // bucket size (requests)                      [1, 1e6]
  double idle_timeout_s = 30.0;     // keep-alive / half-closed connections are closed after  (0, 3600]

  double live_map_rate_hz = 1.0;   // WebSocket "map" frames at most this often   (0, 100]
  double live_scan_rate_hz = 10.0;  // WebSocket "scan" frames per client at most  (0, 100]
  double live_status_rate_hz = 1.0;  // "status" frames to a client that asked (status=1)  (0, 100]
  int live_queue_frames = 64;      // frames waiting per WebSocket client          [1, 65536]
  int live_drop_limit = 256;  // frames dropped without catching up, beyond: close 1008  [1, 1e6]
  double feed_poll_hz = 25.0;  // the server drains the live feed and trajectory this often (0, 1000]
  // 3D: the 3D stage encodes the map (.bt, occupied centres) only when asked; a GET that finds
  // the newest snapshot without a fresh encoding asks and waits at most this long for the next
  // publication, then serves the newest encoding there is. (s, [0, 60]; 0: no wait)
  double map3d_wait_s = 10.0;

  bool origin_allowed(std::string_view origin) const;

  // Empty when every field is in range, else "<field> = <value>: <allowed>".
  std::string validate() const;
};

// What is wrong with an allowed_origins entry (empty: nothing): scheme://host[:port] exactly.
std::string origin_problem(std::string_view origin);

}  // namespace refmap::daemon::http
