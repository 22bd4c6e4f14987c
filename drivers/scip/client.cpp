#include "drivers/scip/client.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <boost/asio/co_spawn.hpp>
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/use_awaitable.hpp>
#include <boost/asio/write.hpp>
#include <cmath>
#include <deque>
#include <optional>
#include <stdexcept>
#include <vector>

#include "drivers/scip/reply_encoder.hpp"
#include "drivers/scip/reply_parser.hpp"
#include "drivers/scip/status.hpp"

namespace refmap::scip {
namespace {

namespace asio = boost::asio;
using asio::awaitable;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using boost::system::error_code;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

auto with_ec(error_code& ec) { return asio::redirect_error(asio::use_awaitable, ec); }

// PROT of VV. The UTM-30LX-EW reports "SCIP 2.2" (its protocol spec, Table 18: SCIP 2.0 with
// the multi-echo extension), older units "SCIP 2.0": the 2.x family speaks this codec.
bool is_scip2(std::string_view prot) {
  return prot.rfind("SCIP 2.", 0) == 0 || prot.rfind("SCIP2.", 0) == 0;
}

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

}  // namespace

std::string_view to_string(LinkState state) {
  switch (state) {
    case LinkState::Disconnected: return "disconnected";
    case LinkState::Connecting: return "connecting";
    case LinkState::Handshaking: return "handshaking";
    case LinkState::Streaming: return "streaming";
    case LinkState::Stopped: return "stopped";
  }
  return "unknown";
}

struct Client::Impl final : ReplySink {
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

  asio::io_context io;
  tcp::socket socket{io};
  tcp::resolver resolver{io};
  asio::steady_timer deadline{io};  // cancels the pending socket operation on expiry
  asio::steady_timer pause{io};     // backoff and TM0 retry waits
  std::atomic<bool> stop_requested{false};
  bool stopping = false;  // io thread only, from here on
  std::uint64_t deadline_generation = 0;
  bool timed_out = false;
  error_code link_error;  // last read/write error other than a timeout

  std::array<char, 16384> buffer{};
  std::int64_t chunk_ns = 0;  // host time the current chunk was received
  ReplyParser parser;
  bool streaming = false;
  bool awaiting_start = false;  // the measurement request is sent, its acknowledgement not read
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

  // ---- deadlines: one timer that cancels whatever the socket is doing ----
  void arm(Clock::duration timeout) {
    timed_out = false;
    const std::uint64_t generation = ++deadline_generation;
    deadline.expires_after(timeout);
    deadline.async_wait([this, generation](const error_code& ec) {
      if (ec || generation != deadline_generation) return;
      timed_out = true;
      error_code ignored;
      socket.cancel(ignored);
    });
  }
  void disarm() {
    ++deadline_generation;
    deadline.cancel();
  }

  void on_stop() {
    stopping = true;
    error_code ignored;
    socket.cancel(ignored);
    resolver.cancel();
    pause.cancel();
  }

  // ---- I/O primitives; false on error, timeout (timed_out) or stop ----
  awaitable<bool> read_chunk(Clock::duration timeout, std::size_t& n) {
    error_code ec;
    arm(timeout);
    n = co_await socket.async_read_some(asio::buffer(buffer), with_ec(ec));
    disarm();
    chunk_ns = now_ns();
    if (n > 0) {
      counters.bytes += n;
      if (tap) tap->on_bytes(Direction::FromSensor, chunk_ns, std::string_view(buffer.data(), n));
    }
    if (stopping) co_return false;
    if (ec && !timed_out) link_error = ec;
    co_return !ec;
  }

  awaitable<bool> send(std::string_view text) {
    if (stopping && text != "QT\n") co_return false;
    if (tap) tap->on_bytes(Direction::ToSensor, now_ns(), text);
    error_code ec;
    arm(options.reply_timeout);
    co_await asio::async_write(socket, asio::buffer(text.data(), text.size()), with_ec(ec));
    disarm();
    if (ec && !timed_out) link_error = ec;
    co_return !ec;
  }

  awaitable<bool> wait(Clock::duration d) {
    if (stopping) co_return false;
    error_code ec;
    pause.expires_after(d);
    co_await pause.async_wait(with_ec(ec));
    co_return !stopping;
  }

  void feed(std::string_view bytes) {
    if (!streaming) handshake_bytes.append(bytes);
    parser.feed(bytes, *this);
    const ParserCounters& p = parser.counters();
    counters.check_errors = p.check_errors;
    counters.resyncs = p.resyncs;
    counters.skipped_blocks = p.skipped_blocks;
    counters.error_status = p.error_status;
  }

  // Reads until a reply with exactly this echo arrives (others are skipped), or timeout.
  awaitable<std::optional<OwnedReply>> await_reply(std::string_view echo) {
    const auto until = Clock::now() + options.reply_timeout;
    for (;;) {
      while (!pending.empty()) {
        OwnedReply r = std::move(pending.front());
        pending.pop_front();
        if (r.echo == echo) co_return r;
      }
      const auto left = until - Clock::now();
      std::size_t n = 0;
      if (left <= Clock::duration::zero() || !co_await read_chunk(left, n)) {
        if (!stopping) {
          spdlog::warn("scip {}: no answer to {} ({})", name, echo,
                       timed_out || left <= Clock::duration::zero() ? "timeout"
                                                                    : link_error.message());
        }
        co_return std::nullopt;
      }
      feed(std::string_view(buffer.data(), n));
    }
  }

  // Sends a command and waits for its reply; logs a status other than 00/99.
  awaitable<std::optional<OwnedReply>> command(std::string_view line) {
    if (!co_await send(line)) co_return std::nullopt;
    auto reply = co_await await_reply(line.substr(0, line.size() - 1));
    if (reply && !reply->ok()) spdlog::warn("scip {}: {}", name, describe_status(reply->echo, reply->status));
    co_return reply;
  }

  // ---- ReplySink ----
  void on_reply(const Reply& reply) override {
    if (const Scan* scan = reply.scan(); scan && streaming) {
      on_scan(*scan);
      return;
    }
    if (streaming) {
      // 00 is the start acknowledgement; anything else (e.g. 21..49: hardware error).
      if (!reply.ok()) spdlog::warn("scip {}: {}", name, describe_status(reply.echo, reply.status));
      return;
    }
    OwnedReply r;
    r.echo = reply.echo;
    r.status = reply.status;
    if (!reply.scan()) r.body = reply.body;
    r.recv_ns = chunk_ns;
    if (reply.offset >= handshake_base) {
      const std::size_t begin = static_cast<std::size_t>(reply.offset - handshake_base);
      const std::size_t end = handshake_bytes.find("\n\n", begin);
      if (end != std::string::npos) r.raw = handshake_bytes.substr(begin, end + 2 - begin);
    }
    pending.push_back(std::move(r));
    // The start acknowledgement: the sensor streams at once, and its first scans may share a
    // read with it; they are the stream's, not stray replies.
    if (awaiting_start && reply.echo == request_echo && reply.status == "00") begin_stream();
  }

  void begin_stream() {
    rejected_since_scan = 0;
    awaiting_start = false;
    streaming = true;
    have_previous = false;
    last_scan = Clock::now();
  }

  void on_error(const ParseError& error) override {
    if (streaming) ++rejected_since_scan;  // a reply that arrived and was not a scan for us
    const std::uint64_t n = ++counters.parse_errors;
    if (n <= 10 || n % 1000 == 0) {
      spdlog::warn("scip {}: {} at byte {} ({}): {} [{} so far]", name, to_string(error.kind),
                   error.offset, error.echo, error.message, n);
    }
  }

  void on_scan(const Scan& scan) {
    ++counters.scans;
    scan_seen = true;
    last_scan = Clock::now();
    const std::uint64_t sensor_ms = clock.add_scan(scan.timestamp_ms, chunk_ns);
    if (have_previous) {
      // A gap of n periods means n-1 scans lost (sensor timestamps, spec 2.9).
      std::uint64_t lost = 0;
      if (sensor_ms > previous_ms) {
        const auto periods =
            std::llround(static_cast<double>(sensor_ms - previous_ms) / scan_period_ms);
        if (periods > 1) lost = static_cast<std::uint64_t>(periods - 1);
      }
      // Finite requests count down the remaining scans in the echo.
      if (options.measurement.num_scans > 0 && previous_remaining - scan.echo.num_scans > 1) {
        lost = std::max<std::uint64_t>(
            lost, static_cast<std::uint64_t>(previous_remaining - scan.echo.num_scans - 1));
      }
      // Replies that arrived but failed to decode are refmapd's discards, not the sensor's.
      const std::uint64_t ours = std::min(lost, rejected_since_scan);
      counters.rejected_scans += ours;
      counters.dropped_scans += lost - ours;
    }
    rejected_since_scan = 0;
    have_previous = true;
    previous_ms = sensor_ms;
    previous_remaining = scan.echo.num_scans;

    const std::int64_t host_ns =
        clock.host_time_ns(sensor_ms) +
        std::chrono::duration_cast<std::chrono::nanoseconds>(options.stamp_to_first_step).count();
    counters.clock_offset_ns = clock.offset_ns();
    counters.drift_ppm = clock.drift_ppm();
    sink.on_scan(TimedScan{scan, host_ns, sensor_ms, scan.timestamp_ms});
    // A sink applying backpressure (lossless runs) may hold us; that is not a stalled sensor.
    last_scan = Clock::now();
    if (request_traits.continuous && options.measurement.num_scans > 0 && scan.echo.num_scans == 0) {
      finished = true;  // the sensor stops by itself after the last requested scan
    }
  }

  // ---- session ----
  awaitable<bool> connect() {
    error_code ec;
    tcp::endpoint endpoint;
    const auto address = asio::ip::make_address(options.host, ec);
    if (!ec) {
      endpoint = tcp::endpoint(address, options.port);
    } else {
      const auto results = co_await resolver.async_resolve(options.host,
                                                           std::to_string(options.port), with_ec(ec));
      if (stopping) co_return false;
      if (ec || results.empty()) {
        spdlog::warn("scip {}: cannot resolve: {}", name, ec ? ec.message() : "no address");
        co_return false;
      }
      endpoint = *results.begin();
    }
    socket.open(endpoint.protocol(), ec);
    if (ec) co_return false;
    arm(options.connect_timeout);
    co_await socket.async_connect(endpoint, with_ec(ec));
    disarm();
    if (stopping || ec) {
      if (!stopping) {
        spdlog::warn("scip {}: connect failed: {}", name, timed_out ? "timeout" : ec.message());
      }
      close();
      co_return false;
    }
    socket.set_option(tcp::no_delay(true), ec);
    if (tap) tap->on_connected(now_ns());
    co_return true;
  }

  void close() {
    error_code ignored;
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
  }

  awaitable<SessionEnd> handshake() {
    streaming = false;
    pending.clear();
    link_error.clear();
    // Drain (what common clients do): LF, then discard whatever comes for a short while.
    if (!co_await send("\n")) co_return SessionEnd::Closed;
    for (auto until = Clock::now() + options.drain_time; Clock::now() < until;) {
      std::size_t n = 0;
      if (!co_await read_chunk(until - Clock::now(), n) && !timed_out) {
        if (stopping) co_return SessionEnd::Stopped;
        // Closed or reset before a single reply: the session never started (a sensor that
        // refuses clients, another client holding it).
        ++counters.handshake_failures;
        spdlog::warn("scip {}: connection closed before the handshake", name);
        co_return SessionEnd::Closed;
      }
    }
    parser.reset();
    handshake_bytes.clear();
    handshake_base = parser.offset();

    auto fail = [this](std::string_view what) {
      if (stopping) return SessionEnd::Stopped;
      ++counters.handshake_failures;
      spdlog::error("scip {}: handshake failed at {}", name, what);
      return link_error ? SessionEnd::Closed : SessionEnd::Failed;
    };

    if (!co_await command("QT\n")) co_return fail("QT");
    auto vv = co_await command("VV\n");
    const auto* version = vv ? std::get_if<VersionInfo>(&vv->body) : nullptr;
    if (!version) co_return fail("VV");
    if (!is_scip2(version->protocol)) {
      ++counters.refused_devices;
      spdlog::error("scip {}: refusing '{}' (PROT '{}'): not a SCIP 2.0 sensor", name,
                    version->product, version->protocol);
      co_return SessionEnd::Refused;
    }
    auto pp = co_await command("PP\n");
    const auto* params = pp ? std::get_if<SensorParams>(&pp->body) : nullptr;
    if (!params) co_return fail("PP");
    auto ii = co_await command("II\n");
    const auto* state = ii ? std::get_if<StateInfo>(&ii->body) : nullptr;
    if (!state) co_return fail("II");
    device = DeviceInfo{*version, *params, *state, vv->raw, pp->raw, ii->raw};
    const int rpm = params->scan_rpm > 0 ? params->scan_rpm : 2400;
    scan_period_ms = 60000.0 / rpm * (options.measurement.scan_interval + 1);
    spdlog::info("scip {}: {} firmware {} serial {} ({})", name, version->product,
                 version->firmware, version->serial, version->protocol);
    if (tap) tap->on_device(device);
    sink.on_device(device);

    clock.begin_session();
    if (options.time_sync && !co_await synchronise()) co_return fail("time synchronisation");

    if (!request_traits.continuous) {
      // Single shot needs the laser on; stream() then requests one scan at a time.
      if (!co_await command("BM\n")) co_return fail("BM");
      co_return SessionEnd::Ready;
    }
    awaiting_start = true;
    auto start = co_await command(request_line);
    awaiting_start = false;
    if (!start || !start->ok()) {
      streaming = false;
      co_return fail(request_echo);
    }
    co_return SessionEnd::Ready;
  }

  // TM0, TM1 x N bracketed by the host clock, TM2 (spec 3.20). false only if the link died;
  // a sensor that refuses TM0 for time_sync_timeout is streamed without TM sync.
  awaitable<bool> synchronise() {
    const auto give_up = Clock::now() + options.time_sync_timeout;
    for (;;) {
      auto tm0 = co_await command("TM0\n");
      if (tm0 && (tm0->status == "00" || tm0->status == "02")) break;
      if (stopping || link_error) co_return false;
      if (Clock::now() + options.time_sync_retry >= give_up) {
        spdlog::warn("scip {}: TM0 not accepted for {} ms: streaming with receive-time stamps",
                     name, options.time_sync_timeout.count());
        co_return true;
      }
      if (!co_await wait(options.time_sync_retry)) co_return false;
    }
    std::vector<SyncSample> samples;
    samples.reserve(static_cast<std::size_t>(std::max(options.time_sync_queries, 1)));
    for (int i = 0; i < std::max(options.time_sync_queries, 1); ++i) {
      const std::int64_t sent = now_ns();
      auto tm1 = co_await command("TM1\n");
      if (!tm1) {
        if (stopping || link_error) co_return false;
        continue;
      }
      if (const auto* t = std::get_if<TimeInfo>(&tm1->body)) {
        samples.push_back(SyncSample{sent, t->timestamp_ms, tm1->recv_ns});
      }
    }
    auto tm2 = co_await command("TM2\n");
    if (!tm2 && (stopping || link_error)) co_return false;
    if (const auto result = clock.add_sync_batch(samples)) {
      counters.time_synchronised = true;
      counters.clock_offset_ns = clock.offset_ns();
      counters.drift_ppm = clock.drift_ppm();
      spdlog::info("scip {}: clock offset {:.3f} ms (round trip {:.3f} ms, {} samples)", name,
                   static_cast<double>(result->offset_ns) * 1e-6,
                   static_cast<double>(result->round_trip_ns) * 1e-6, samples.size());
    }
    co_return true;
  }

  awaitable<SessionEnd> stream() {
    if (!streaming) begin_stream();  // a continuous request started it at its acknowledgement
    last_scan = Clock::now();
    ++counters.sessions;
    set_link(LinkState::Streaming);
    if (!request_traits.continuous && !co_await send(request_line)) co_return SessionEnd::Closed;
    for (;;) {
      if (stopping) co_return SessionEnd::Stopped;
      if (finished) co_return SessionEnd::Finished;
      const auto left = last_scan + options.stall_timeout - Clock::now();
      std::size_t n = 0;
      const bool ok = left > Clock::duration::zero() && co_await read_chunk(left, n);
      if (n > 0) {
        scan_seen = false;
        feed(std::string_view(buffer.data(), n));
      }
      if (!ok) {
        if (stopping) co_return SessionEnd::Stopped;
        if (finished) co_return SessionEnd::Finished;
        if (link_error) {
          spdlog::warn("scip {}: connection lost: {}", name, link_error.message());
          co_return SessionEnd::Closed;
        }
        ++counters.stalls;
        spdlog::warn("scip {}: no scan for {} ms: reconnecting", name,
                     options.stall_timeout.count());
        co_return SessionEnd::Stalled;
      }
      if (!request_traits.continuous && scan_seen && !co_await send(request_line)) {
        co_return SessionEnd::Closed;
      }
    }
  }

  awaitable<SessionEnd> session(bool& connected) {
    set_link(LinkState::Connecting);
    if (!co_await connect()) {
      if (!stopping) ++counters.connect_failures;
      co_return SessionEnd::Failed;
    }
    if (connected) ++counters.reconnects;
    connected = true;
    set_link(LinkState::Handshaking);
    const SessionEnd end = co_await handshake();
    if (end != SessionEnd::Ready) co_return end;
    co_return co_await stream();
  }

  awaitable<void> main_loop() {
    auto backoff = options.backoff_initial;
    bool connected = false;
    while (!stopping) {
      SessionEnd end = SessionEnd::Failed;
      const std::uint64_t sessions_before = counters.sessions;
      try {
        end = co_await session(connected);
      } catch (const std::exception& e) {
        spdlog::error("scip {}: session aborted: {}", name, e.what());
      }
      if (socket.is_open()) {
        if (end == SessionEnd::Stopped || end == SessionEnd::Finished) {
          co_await send("QT\n");  // leave the sensor idle (and out of time-adjust mode)
        }
        close();
      }
      streaming = false;
      if (stopping || end == SessionEnd::Finished) break;
      if (options.stop_on_disconnect && connected) break;
      if (counters.sessions != sessions_before) backoff = options.backoff_initial;
      set_link(LinkState::Disconnected);
      if (!co_await wait(backoff)) break;
      backoff = std::min(backoff * 2, options.backoff_max);
    }
    set_link(LinkState::Stopped);
  }
};

Client::Client(ClientOptions options, ScanSink& sink, WireTap* tap)
    : impl_(std::make_unique<Impl>(std::move(options), sink, tap)) {}

Client::~Client() = default;

void Client::run() {
  Impl& impl = *impl_;
  impl.io.restart();
  impl.stopping = impl.stop_requested.load();
  impl.finished = false;
  asio::co_spawn(impl.io, impl.main_loop(), [&impl](std::exception_ptr e) {
    if (!e) return;
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& ex) {
      spdlog::error("scip {}: client stopped by an error: {}", impl.name, ex.what());
    }
    impl.set_link(LinkState::Stopped);
  });
  impl.io.run();
}

void Client::stop() {
  impl_->stop_requested = true;
  asio::post(impl_->io, [impl = impl_.get()] { impl->on_stop(); });
}

const ClientCounters& Client::counters() const { return impl_->counters; }

}  // namespace refmap::scip
