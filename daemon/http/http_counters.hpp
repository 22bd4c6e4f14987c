// The server's own counters: written by the server thread, readable from any thread (relaxed
// atomics: each value is exact, a set of them is not a consistent snapshot).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

namespace refmap::daemon::http {

// Why a request was refused (the "error" code of its JSON body).
enum class Rejection : std::uint8_t {
  kBadRequest,         // 400 malformed HTTP, bad query, bad JSON body
  kUnauthorized,       // 401 missing or wrong bearer token
  kNotFound,           // 404
  kMethodNotAllowed,   // 405
  kPayloadTooLarge,    // 413
  kHeaderTooLarge,     // 431
  kRateLimited,        // 429
  kTooManyConnections, // 503 at accept
  kTooManyFromAddress, // closed at accept: the client address has its share of connections
  kForbiddenOrigin,    // 403 a state-changing request from a browser origin not allowed
  kHeadTimeout,        // closed: the request head did not arrive in time
  kCount
};
const char* to_string(Rejection r);

struct HttpCounters {
  using Counter = std::atomic<std::uint64_t>;
  Counter connections_accepted{0};
  std::atomic<std::int64_t> connections_open{0};  // HTTP and WebSocket
  Counter requests{0};                            // parsed requests (and malformed attempts)
  std::array<Counter, 6> responses{};             // by status class: [1] = 1xx ... [5] = 5xx
  std::array<Counter, static_cast<std::size_t>(Rejection::kCount)> rejected{};
  std::atomic<std::int64_t> ws_clients{0};  // connected now
  Counter ws_connects{0};
  Counter ws_frames_sent{0};
  Counter ws_frames_dropped{0};
  Counter ws_slow_disconnects{0};  // closed with 1008 "too slow"
  Counter handler_exceptions{0};   // exceptions that escaped a handler of the server loop

  void count_response(unsigned status) {
    const unsigned cls = status / 100;
    if (cls >= 1 && cls <= 5) responses[cls].fetch_add(1, std::memory_order_relaxed);
  }
  void count(Rejection r) {
    rejected[static_cast<std::size_t>(r)].fetch_add(1, std::memory_order_relaxed);
  }
  std::uint64_t get(Rejection r) const {
    return rejected[static_cast<std::size_t>(r)].load(std::memory_order_relaxed);
  }
  std::uint64_t responses_of_class(unsigned cls) const {
    return cls >= 1 && cls <= 5 ? responses[cls].load(std::memory_order_relaxed) : 0;
  }
};

// Prometheus text format 0.0.4 lines (refmap_http_*), with HELP and TYPE.
std::string to_prometheus(const HttpCounters& counters);

}  // namespace refmap::daemon::http
