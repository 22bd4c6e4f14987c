#include "drivers/scip/client.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/co_spawn.hpp>
#include <boost/asio/post.hpp>
#include <vector>

#include "drivers/scip/client_impl.hpp"

// GCC 12 reports a false -Wmismatched-new-delete on Boost.Asio's coroutine frames (their
// operator new and delete are a matched pair of its own) once they are defined out of line.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace refmap::scip {
namespace {

namespace asio = boost::asio;

// PROT of VV. The UTM-30LX-EW reports "SCIP 2.2" (its protocol spec, Table 18: SCIP 2.0 with
// the multi-echo extension), older units "SCIP 2.0": the 2.x family speaks this codec.
bool is_scip2(std::string_view prot) {
  return prot.rfind("SCIP 2.", 0) == 0 || prot.rfind("SCIP2.", 0) == 0;
}

}  // namespace

std::string_view to_string(LinkState state) {
  switch (state) {
    case LinkState::Disconnected:
      return "disconnected";
    case LinkState::Connecting:
      return "connecting";
    case LinkState::Handshaking:
      return "handshaking";
    case LinkState::Streaming:
      return "streaming";
    case LinkState::Stopped:
      return "stopped";
  }
  return "unknown";
}

auto Client::Impl::handshake() -> awaitable<SessionEnd> {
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
  spdlog::info("scip {}: {} firmware {} serial {} ({})", name, version->product, version->firmware,
               version->serial, version->protocol);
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
auto Client::Impl::synchronise() -> awaitable<bool> {
  const auto give_up = Clock::now() + options.time_sync_timeout;
  for (;;) {
    auto tm0 = co_await command("TM0\n");
    if (tm0 && (tm0->status == "00" || tm0->status == "02")) break;
    if (stopping || link_error) co_return false;
    if (Clock::now() + options.time_sync_retry >= give_up) {
      spdlog::warn("scip {}: TM0 not accepted for {} ms: streaming with receive-time stamps", name,
                   options.time_sync_timeout.count());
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

auto Client::Impl::stream() -> awaitable<SessionEnd> {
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
      spdlog::warn("scip {}: no scan for {} ms: reconnecting", name, options.stall_timeout.count());
      co_return SessionEnd::Stalled;
    }
    if (!request_traits.continuous && scan_seen && !co_await send(request_line)) {
      co_return SessionEnd::Closed;
    }
  }
}

auto Client::Impl::session(bool& connected) -> awaitable<SessionEnd> {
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

auto Client::Impl::main_loop() -> awaitable<void> {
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
      // Leave the sensor idle (and out of time-adjust mode).
      if (end == SessionEnd::Stopped || end == SessionEnd::Finished) co_await quit();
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
