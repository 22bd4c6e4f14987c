// Ethernet client for the UTM-30LX-EW (SCIP 2.0 over TCP, Boost.Asio).
//
// Connects with a timeout, drains, stops any running measurement (QT), identifies the sensor
// (VV, PP, II), optionally synchronises clocks (TM0, TM1 x N, TM2), then starts the configured
// measurement and streams scans to a ScanSink. It keeps running when the scanner is absent or
// goes away: reconnect with backoff, re-handshake, resume. A stalled stream counts as a fault
// and reconnects. stop() ends the session cleanly (QT) and makes run() return.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "drivers/scip/command.hpp"
#include "drivers/scip/reply.hpp"
#include "drivers/scip/time_sync.hpp"

namespace refmap::scip {

struct ClientOptions {
  std::string host = "192.168.0.10";
  std::uint16_t port = 10940;
  MeasurementRequest measurement{};  // default NE0000108001000
  std::chrono::milliseconds connect_timeout{2000};
  std::chrono::milliseconds reply_timeout{1000};  // handshake replies
  std::chrono::milliseconds stall_timeout{1000};  // no scan for this long = fault, reconnect
  std::chrono::milliseconds backoff_initial{100};
  std::chrono::milliseconds backoff_max{1000};  // scanner.reconnect_max_s: a returning scanner waits at most this
  bool time_sync = true;
  int time_sync_queries = 10;
  bool stop_on_disconnect = false;  // batch runs: end run() when the peer closes
  // Which point of the scan the sensor stamp marks, as an offset added to the stamp (the
  // sources disagree whether it marks step 0 or the rear): host time of step 0 = stamp + this.
  std::chrono::microseconds stamp_to_first_step{0};
  // LF sent on connect, then whatever arrives for this long is discarded (a previous
  // client's stream, a half-sent reply).
  std::chrono::milliseconds drain_time{50};
  // TM0 can fail for a few seconds after connect while the sensor boots: retried every
  // time_sync_retry until time_sync_timeout, then the stream starts without TM sync (host
  // times from the lower envelope of receive times).
  std::chrono::milliseconds time_sync_timeout{5000};
  std::chrono::milliseconds time_sync_retry{250};
  ClockEstimator::Options clock{};
};

// What the handshake learnt about the device, with the raw reply bytes for capture headers.
struct DeviceInfo {
  VersionInfo version;
  SensorParams params;
  StateInfo state;
  std::string vv_reply, pp_reply, ii_reply;  // raw bytes as received
};

enum class LinkState : std::uint8_t { Disconnected, Connecting, Handshaking, Streaming, Stopped };
std::string_view to_string(LinkState state);

// A decoded scan with its times. `scan` is valid during the callback only.
struct TimedScan {
  const Scan& scan;
  std::int64_t host_time_ns;       // host (steady clock) time of the scan's first step
  std::uint64_t sensor_time_ms;    // sensor stamp with the 24-bit wrap unwrapped
  std::uint32_t raw_stamp_ms;      // the stamp as sent
};

class ScanSink {
 public:
  virtual ~ScanSink() = default;
  virtual void on_scan(const TimedScan& scan) = 0;
  virtual void on_link(LinkState /*state*/) {}
  virtual void on_device(const DeviceInfo& /*device*/) {}
};

// Sees every byte on the wire, for capture files. host_time_ns: steady clock.
enum class Direction : std::uint8_t { FromSensor = 0, ToSensor = 1 };
class WireTap {
 public:
  virtual ~WireTap() = default;
  virtual void on_connected(std::int64_t /*host_time_ns*/) {}
  virtual void on_bytes(Direction dir, std::int64_t host_time_ns, std::string_view bytes) = 0;
  virtual void on_device(const DeviceInfo& /*device*/) {}
};

struct ClientCounters {
  // check_errors: replies discarded for a bad check character; resyncs: bursts of skipped
  // bytes (skipped_blocks: every block skipped); dropped_scans: scans the sensor's time stamps
  // say were sent but never arrived (the sensor's or the wire's loss); rejected_scans: gaps in
  // the stamps where a reply did arrive but failed to decode (refmapd discarded it).
  std::atomic<std::uint64_t> scans{0}, bytes{0}, check_errors{0}, resyncs{0}, skipped_blocks{0},
      reconnects{0}, dropped_scans{0}, rejected_scans{0}, stalls{0}, parse_errors{0}, error_status{0};
  // reconnects: connections made after the first one. Faults that end a session attempt:
  std::atomic<std::uint64_t> connect_failures{0};    // refused, unreachable, timed out
  std::atomic<std::uint64_t> handshake_failures{0};  // no or bad answer to QT/VV/PP/II/start
  std::atomic<std::uint64_t> refused_devices{0};     // not a SCIP 2.x sensor
  std::atomic<std::uint64_t> sessions{0};            // handshakes that reached streaming
  std::atomic<bool> time_synchronised{false};        // offset from TM1 (else receive times)
  std::atomic<std::int64_t> clock_offset_ns{0};  // host - sensor
  std::atomic<double> drift_ppm{0.0};
  std::atomic<LinkState> link{LinkState::Disconnected};
};

class Client {
 public:
  Client(ClientOptions options, ScanSink& sink, WireTap* tap = nullptr);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Runs sessions until stop() (or, with stop_on_disconnect, until the peer closes).
  void run();
  // Thread-safe; run() returns soon after.
  void stop();
  const ClientCounters& counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace refmap::scip
