// Replays a capture (or a plain byte file of sensor output) through the same ReplyParser the
// live client uses and delivers scans to the same ScanSink, paced at the recorded times or as
// fast as the sink takes them. Damage in the file ends the replay with a report, not a crash.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/client.hpp"
#include "drivers/scip/reply_parser.hpp"
#include "drivers/scip/time_sync.hpp"

namespace refmap::scip {

// Where TimedScan::host_time_ns comes from.
enum class ReplayClock : std::uint8_t {
  // The recorded host receive time of the bytes that completed the scan reply (arrival).
  Receive,
  // Sensor stamp (unwrapped) + host - sensor offset, estimated from the stream by the live
  // client's ClockEstimator: TM1 queries bracketed by their recorded requests, else the lower
  // envelope of (receive - stamp); plus stamp_to_first_step. Like the live client's times.
  SensorStamp,
};

struct ReplayOptions {
  bool paced = false;            // false: as fast as the sink takes them (lossless)
  double speed = 1.0;            // paced: recorded time / speed between scans (2 = twice as fast)
  bool loop = false;             // start again at the end of the file
  std::uint64_t max_passes = 0;  // with loop: stop after this many passes (0 = until stop())
  ReplayClock clock = ReplayClock::Receive;
  std::chrono::microseconds stamp_to_first_step{0};  // as ClientOptions::stamp_to_first_step
};

struct ReplayReport {
  std::uint64_t passes = 0;   // passes over the file that were started
  std::uint64_t records = 0;  // good records read (all passes)
  std::uint64_t sensor_bytes = 0;
  std::uint64_t sessions = 0;  // SessionStart records
  std::uint64_t replies = 0;   // decoded replies, any status
  std::uint64_t scans = 0;     // scans delivered to the sink
  // Scans after the host's closing QT: in flight when the live client quit, read and dropped
  // by it, so not delivered here either.
  std::uint64_t scans_after_quit = 0;
  std::uint64_t parse_errors = 0;
  std::uint64_t error_status = 0;  // replies with a status other than 00/99
  bool plain_bytes = false;        // the file had no capture magic
  bool stopped = false;            // ended by stop()
  // How the (last) pass over the file ended: Complete unless the file is damaged (Reading if
  // stop() ended it).
  CaptureStatus end_status = CaptureStatus::Reading;
  std::uint64_t end_offset = 0;  // file offset where reading stopped
  std::string end_message;       // empty when Complete
  bool complete() const { return end_status == CaptureStatus::Complete; }
};

class ReplaySource : private ReplySink {
 public:
  // `observer`, if given, also sees every decoded reply and parse error.
  ReplaySource(std::filesystem::path path, ReplayOptions options, ScanSink& sink,
               ReplySink* observer = nullptr);
  ReplaySource(const ReplaySource&) = delete;
  ReplaySource& operator=(const ReplaySource&) = delete;

  // Replays until the end of the file (or of the last pass) or stop(). Call from one thread.
  ReplayReport run();
  // Thread-safe; interrupts a paced wait, run() returns soon after.
  void stop();
  // Any thread: file bytes read so far in this pass (records whole; the progress line's count).
  std::uint64_t bytes_read() const { return bytes_read_.load(std::memory_order_relaxed); }

 private:
  void on_reply(const Reply& reply) override;
  void on_error(const ParseError& error) override;
  void start_session();
  void note_request(std::string_view request, std::int64_t host_time_ns);  // a HostRequest record
  void flush_parser();
  void end_sync_batch();
  bool wait_until_due(std::int64_t host_time_ns);  // false if stopped

  std::filesystem::path path_;
  ReplayOptions options_;
  ScanSink& sink_;
  ReplySink* observer_;
  ReplyParser parser_;
  std::uint64_t synthetic_bytes_ = 0;  // LFs fed by flush_parser(), not from the file
  ReplayReport report_;

  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> bytes_read_{0};
  std::mutex mutex_;
  std::condition_variable wake_;

  // Clock state. A plain byte file has no host times: its stamps are only unwrapped.
  ClockEstimator clock_;
  StampUnwrapper plain_unwrap_;
  bool plain_ = false;
  std::int64_t record_time_ns_ = 0;  // receive time of the record being parsed
  std::int64_t tm1_sent_ns_ = -1;    // send time of the pending TM1 request, -1: none
  bool quit_sent_ = false;           // the host sent QT and no measurement request since
  static constexpr std::size_t kMaxSyncSamples = 64;
  std::array<SyncSample, kMaxSyncSamples> sync_{};  // the TM1 queries of the current batch
  std::size_t sync_count_ = 0;

  // Loop passes are shifted so host times keep increasing.
  std::int64_t pass_shift_ns_ = 0;
  std::int64_t pass_first_ns_ = 0, pass_last_ns_ = 0;
  bool pass_has_time_ = false;

  // Pacing origin: the first delivered scan's host time and the wall time it was delivered.
  bool paced_started_ = false;
  std::int64_t pace_host_origin_ns_ = 0;
  std::chrono::steady_clock::time_point pace_wall_origin_;
};

}  // namespace refmap::scip
