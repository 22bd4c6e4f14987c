#include "drivers/scip/replay_source.hpp"

#include <algorithm>
#include <utility>

#include "drivers/scip/command.hpp"

namespace refmap::scip {
namespace {

constexpr std::int64_t kScanPeriodNs = 25 * kNsPerMs;  // 2400 rpm: gap between loop passes

}  // namespace

ReplaySource::ReplaySource(std::filesystem::path path, ReplayOptions options, ScanSink& sink,
                           ReplySink* observer)
    : path_(std::move(path)), options_(options), sink_(sink), observer_(observer) {
  if (!(options_.speed > 0.0)) options_.speed = 1.0;
}

void ReplaySource::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
}

void ReplaySource::start_session() {
  flush_parser();
  parser_.reset();
  end_sync_batch();
  clock_.begin_session();
  plain_unwrap_.reset();
  tm1_sent_ns_ = -1;
  quit_sent_ = false;
  sink_.on_link(LinkState::Streaming);
}

// A reply cut off by the end of a session or file is reported as a parse error: two LFs end
// it (harmless when the parser is between replies).
// Those LFs are not input: offsets passed to the observer exclude them.
void ReplaySource::flush_parser() {
  constexpr std::string_view kEndOfReply = "\n\n";
  parser_.feed(kEndOfReply, *this);
  synthetic_bytes_ += kEndOfReply.size();
}

// The TM1 queries of a TM0 ... TM2 phase form one batch, as in the live client.
void ReplaySource::end_sync_batch() {
  if (sync_count_ > 0)
    clock_.add_sync_batch(std::span<const SyncSample>(sync_.data(), sync_count_));
  sync_count_ = 0;
}

bool ReplaySource::wait_until_due(std::int64_t host_time_ns) {
  if (!options_.paced) return !stop_;
  const auto now = std::chrono::steady_clock::now();
  if (!paced_started_) {
    paced_started_ = true;
    pace_host_origin_ns_ = host_time_ns;
    pace_wall_origin_ = now;
    return !stop_;
  }
  const double wall_ns =
      static_cast<double>(std::max<std::int64_t>(0, host_time_ns - pace_host_origin_ns_)) /
      options_.speed;
  const auto due = pace_wall_origin_ + std::chrono::nanoseconds(static_cast<std::int64_t>(wall_ns));
  std::unique_lock lock(mutex_);
  wake_.wait_until(lock, due, [this] { return stop_.load(); });
  return !stop_;
}

void ReplaySource::on_error(const ParseError& error) {
  ++report_.parse_errors;
  if (!observer_) return;
  ParseError shifted = error;
  shifted.offset -= synthetic_bytes_;
  observer_->on_error(shifted);
}

void ReplaySource::note_request(std::string_view request, std::int64_t host_time_ns) {
  if (request.substr(0, 3) == "TM1") tm1_sent_ns_ = host_time_ns;
  if (request.substr(0, 2) == "QT") {
    quit_sent_ = true;
  } else if (parse_measurement_request(request.substr(0, request.find('\n')))) {
    quit_sent_ = false;
  }
}

void ReplaySource::on_reply(const Reply& reply) {
  ++report_.replies;
  if (!reply.ok()) ++report_.error_status;
  if (observer_) {
    if (synthetic_bytes_ == 0) {
      observer_->on_reply(reply);
    } else {
      Reply shifted = reply;  // no allocation for scans: the body is a pointer
      shifted.offset -= synthetic_bytes_;
      observer_->on_reply(shifted);
    }
  }

  if (const auto* t = std::get_if<TimeInfo>(&reply.body)) {
    // A TM1 answer bracketed by its recorded request is a sync sample.
    if (tm1_sent_ns_ >= 0 && record_time_ns_ >= tm1_sent_ns_ && sync_count_ < kMaxSyncSamples) {
      sync_[sync_count_++] = SyncSample{tm1_sent_ns_, t->timestamp_ms, record_time_ns_};
    }
    tm1_sent_ns_ = -1;
    return;
  }
  end_sync_batch();

  const Scan* scan = reply.scan();
  if (!scan || stop_) return;
  if (quit_sent_) {
    ++report_.scans_after_quit;
    return;
  }
  const std::int64_t first_step_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(options_.stamp_to_first_step).count();
  std::uint64_t sensor_ms;
  std::int64_t host_time;
  if (plain_) {
    sensor_ms = plain_unwrap_.unwrap(scan->timestamp_ms);
    host_time = static_cast<std::int64_t>(sensor_ms) * kNsPerMs + first_step_ns;
  } else {
    sensor_ms = clock_.add_scan(scan->timestamp_ms, record_time_ns_);
    host_time = options_.clock == ReplayClock::Receive
                    ? record_time_ns_
                    : clock_.host_time_ns(sensor_ms) + first_step_ns;
  }
  host_time += pass_shift_ns_;
  if (!wait_until_due(host_time)) return;
  if (!pass_has_time_) {
    pass_has_time_ = true;
    pass_first_ns_ = host_time;
  }
  pass_last_ns_ = host_time;
  ++report_.scans;
  sink_.on_scan(TimedScan{*scan, host_time, sensor_ms, scan->timestamp_ms});
}

ReplayReport ReplaySource::run() {
  report_ = ReplayReport{};
  paced_started_ = false;
  pass_shift_ns_ = 0;
  clock_.reset();
  for (;;) {
    CaptureReader reader(path_, /*accept_plain_bytes=*/true);
    plain_ = reader.plain_bytes();
    report_.plain_bytes = plain_;
    ++report_.passes;
    pass_has_time_ = false;
    bytes_read_.store(0, std::memory_order_relaxed);
    clock_.reset();  // each pass replays the same clocks again
    const std::uint64_t scans_before = report_.scans;
    bool session_open = false;

    while (!stop_) {
      const auto record = reader.next();
      if (!record) break;
      ++report_.records;
      bytes_read_.store(reader.offset(), std::memory_order_relaxed);
      // Bytes before any SessionStart (plain files, hand-made captures) form one session.
      if (!session_open && record->type != RecordType::SessionStart) {
        start_session();
        session_open = true;
      }
      switch (record->type) {
        case RecordType::SessionStart:
          ++report_.sessions;
          start_session();
          session_open = true;
          break;
        case RecordType::DeviceInfo:
          if (auto replies = decode_device_payload(record->payload)) {
            sink_.on_device(device_info_from_replies(*replies));
          }
          break;
        case RecordType::HostRequest:
          note_request(record->payload, record->host_time_ns);
          break;
        case RecordType::SensorBytes:
          record_time_ns_ = record->host_time_ns;
          report_.sensor_bytes += record->payload.size();
          parser_.feed(record->payload, *this);
          break;
      }
    }
    if (!stop_) flush_parser();
    report_.end_status = reader.status();  // Reading if stopped mid-file
    report_.end_offset = reader.offset();
    report_.end_message = reader.message();
    if (stop_) {
      report_.stopped = true;
      break;
    }
    // Loop only over a file that gives scans, or a damaged header would spin.
    const bool again = options_.loop && report_.scans > scans_before &&
                       (options_.max_passes == 0 || report_.passes < options_.max_passes);
    if (!again) break;
    pass_shift_ns_ += (pass_last_ns_ - pass_first_ns_) + kScanPeriodNs;
  }
  sink_.on_link(LinkState::Stopped);
  return report_;
}

}  // namespace refmap::scip
