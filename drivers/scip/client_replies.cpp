// The client's ReplySink: handshake replies kept for the session, scans stamped and counted
// (lost by the sensor or discarded here) and handed to the ScanSink.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "drivers/scip/client_impl.hpp"

namespace refmap::scip {

void Client::Impl::feed(std::string_view bytes) {
  if (!streaming) handshake_bytes.append(bytes);
  parser.feed(bytes, *this);
  const ParserCounters& p = parser.counters();
  counters.check_errors = p.check_errors;
  counters.resyncs = p.resyncs;
  counters.skipped_blocks = p.skipped_blocks;
  counters.error_status = p.error_status;
}

void Client::Impl::on_reply(const Reply& reply) {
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

void Client::Impl::begin_stream() {
  rejected_since_scan = 0;
  awaiting_start = false;
  streaming = true;
  have_previous = false;
  last_scan = Clock::now();
}

void Client::Impl::on_error(const ParseError& error) {
  if (streaming) ++rejected_since_scan;  // a reply that arrived and was not a scan for us
  const std::uint64_t n = ++counters.parse_errors;
  if (n <= 10 || n % 1000 == 0) {
    spdlog::warn("scip {}: {} at byte {} ({}): {} [{} so far]", name, to_string(error.kind),
                 error.offset, error.echo, error.message, n);
  }
}

void Client::Impl::on_scan(const Scan& scan) {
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

}  // namespace refmap::scip
