// Client's implementation, shared by its translation units (private to drivers/scip): the
// session state that lives on the client's io thread, and the operations on it. client_link.cpp
// holds the socket (deadlines, reads and writes, connect, quit), client_replies.cpp turns parsed
// replies into scans and counters, client.cpp runs the session (handshake, time sync, stream).
#pragma once

#include <array>
#include <atomic>
#include <boost/asio/awaitable.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/use_awaitable.hpp>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>

#include "drivers/scip/client.hpp"
#include "drivers/scip/reply_parser.hpp"
#include "drivers/scip/status.hpp"

namespace refmap::scip {

struct Client::Impl final : ReplySink {
  using Clock = std::chrono::steady_clock;
  using error_code = boost::system::error_code;
  using tcp = boost::asio::ip::tcp;
  template <class T>
  using awaitable = boost::asio::awaitable<T>;

  // A handshake reply kept past the parser callback.
  struct OwnedReply {
    std::string echo, status;
    ReplyBody body;  // never a scan
    std::string raw;
    std::int64_t recv_ns = 0;
    bool ok() const { return is_success_status(status); }
  };

  // Ready: the handshake is done and the measurement started; the others end a session.
  enum class SessionEnd { Ready, Stopped, Finished, Closed, Failed, Refused, Stalled };

  static std::int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
        .count();
  }
  static auto with_ec(error_code& ec) {
    return boost::asio::redirect_error(boost::asio::use_awaitable, ec);
  }

  Impl(ClientOptions o, ScanSink& s, WireTap* t)
      : options(std::move(o)), sink(s), tap(t), clock(options.clock) {
    request_line = encode_request(options.measurement);  // throws on a bad configuration
    request_echo = request_line.substr(0, request_line.size() - 1);
    request_traits = traits(options.measurement.kind);
    name = options.host + ":" + std::to_string(options.port);
  }

  ClientOptions options;
  ScanSink& sink;
  WireTap* tap;
  ClientCounters counters;
  std::string name, request_line, request_echo;
  MeasurementTraits request_traits{};

  boost::asio::io_context io;
  tcp::socket socket{io};
  tcp::resolver resolver{io};
  boost::asio::steady_timer deadline{io};  // cancels the pending socket operation on expiry
  boost::asio::steady_timer pause{io};     // backoff and TM0 retry waits
  std::atomic<bool> stop_requested{false};
  bool stopping = false;  // io thread only, from here on
  std::uint64_t deadline_generation = 0;
  bool timed_out = false;
  error_code link_error;  // last read/write error other than a timeout

  std::array<char, 16384> buffer{};
  std::int64_t chunk_ns = 0;  // host time the current chunk was received
  ReplyParser parser;
  bool streaming = false;
  bool awaiting_start = false;     // the measurement request is sent, its acknowledgement not read
  std::deque<OwnedReply> pending;  // handshake replies
  std::string handshake_bytes;     // for DeviceInfo's raw replies
  std::uint64_t handshake_base = 0;

  ClockEstimator clock;
  DeviceInfo device;
  double scan_period_ms = 25.0;
  bool have_previous = false;
  std::uint64_t rejected_since_scan = 0;  // parse errors while streaming since the last scan
  std::uint64_t previous_ms = 0;
  int previous_remaining = 0;
  Clock::time_point last_scan{};
  bool scan_seen = false;  // in the current chunk, for single-shot re-requests
  bool finished = false;

  void set_link(LinkState state) {
    if (counters.link.exchange(state) != state) sink.on_link(state);
  }

  // ---- deadlines: one timer that cancels whatever the socket is doing (client_link.cpp) ----
  void arm(Clock::duration timeout);
  void disarm();
  void on_stop();

  // ---- I/O (client_link.cpp) ----
  // One read with a deadline: the bytes counted and tapped, chunk_ns set; the error as it came.
  auto read_some(Clock::duration timeout, std::size_t& n) -> awaitable<error_code>;
  // These: false on error, timeout (timed_out) or stop.
  auto read_chunk(Clock::duration timeout, std::size_t& n) -> awaitable<bool>;
  auto send(std::string_view text) -> awaitable<bool>;
  auto wait(Clock::duration d) -> awaitable<bool>;
  auto await_reply(std::string_view echo) -> awaitable<std::optional<OwnedReply>>;
  // Sends a command and waits for its reply; logs a status other than 00/99.
  auto command(std::string_view line) -> awaitable<std::optional<OwnedReply>>;
  auto connect() -> awaitable<bool>;
  void close();
  // Ends a session as the sensor expects: QT, then its reply, reading past the scans still in
  // flight (client_link.cpp).
  auto quit() -> awaitable<void>;

  // ---- ReplySink: replies to scans and counters (client_replies.cpp) ----
  void feed(std::string_view bytes);
  void on_reply(const Reply& reply) override;
  void begin_stream();
  void on_error(const ParseError& error) override;
  void on_scan(const Scan& scan);

  // ---- session (client.cpp) ----
  auto handshake() -> awaitable<SessionEnd>;
  // TM0, TM1 x N bracketed by the host clock, TM2 (spec 3.20). false only if the link died;
  // a sensor that refuses TM0 for time_sync_timeout is streamed without TM sync.
  auto synchronise() -> awaitable<bool>;
  auto stream() -> awaitable<SessionEnd>;
  auto session(bool& connected) -> awaitable<SessionEnd>;
  auto main_loop() -> awaitable<void>;
};

}  // namespace refmap::scip
