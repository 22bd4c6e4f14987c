// Host <-> sensor clock estimation (protocol spec 3.20 "TM", 2.9 time data). Pure: fed
// samples, owns no clock and no socket.
//
// Conventions: host times are steady-clock nanoseconds; sensor times are milliseconds of the
// sensor's 24-bit counter, unwrapped to 64 bits. offset = host - sensor (ns), so that
// host_time_ns(s) = s * 1e6 + offset(s). drift is d(offset)/d(sensor time) in ppm.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace refmap::scip {

inline constexpr std::uint32_t kStampBits = 24;
inline constexpr std::uint64_t kStampModulus = std::uint64_t{1} << kStampBits;  // ms
inline constexpr std::int64_t kNsPerMs = 1'000'000;  // sensor stamps (ms) to host clock (ns)

// Unwraps the 24-bit millisecond stamp (wraps every 16777.216 s). Each stamp is taken as the
// nearest one, modulo 2^24, to the previous stamp, or to a hint where a hint is given.
class StampUnwrapper {
 public:
  std::uint64_t unwrap(std::uint32_t raw);
  // For the first stamp after a gap of unknown length: the unwrapped value nearest to
  // `expected_ms` (e.g. predicted from the host clock) becomes the reference.
  std::uint64_t unwrap_near(std::uint32_t raw, std::uint64_t expected_ms);
  bool started() const { return started_; }
  void reset() { started_ = false; last_ = 0; }

 private:
  bool started_ = false;
  std::uint64_t last_ = 0;
};

// One TM1 query bracketed by the host clock.
struct SyncSample {
  std::int64_t host_send_ns = 0;
  std::uint32_t sensor_ms = 0;  // raw 24-bit
  std::int64_t host_recv_ns = 0;
  std::int64_t round_trip_ns() const { return host_recv_ns - host_send_ns; }
};

struct SyncResult {
  std::size_t chosen = 0;        // index of the shortest round trip in the batch
  std::int64_t offset_ns = 0;    // host - sensor at that sample
  std::int64_t round_trip_ns = 0;
  std::uint64_t sensor_ms = 0;   // unwrapped
};

class ClockEstimator {
 public:
  struct Options {
    // Scan stamps vs receive times: the minimum of (receive - stamp) over each window is a
    // lower envelope (offset + the shortest latency); its slope is the drift.
    std::uint64_t envelope_window_ms = 2000;
    // Drift needs a baseline this long (ms quantisation: 1 ms over 100 s is 10 ppm).
    std::uint64_t min_drift_span_ms = 20000;
    // |drift| beyond this is not a clock (a reboot, a host clock jump): ignored.
    double max_drift_ppm = 500.0;
    // A new session whose offset differs more than this from the prediction means the sensor
    // clock restarted (power cycle, RS): the estimate starts over.
    std::int64_t restart_tolerance_ns = 200'000'000;
  };

  ClockEstimator();
  explicit ClockEstimator(Options options);

  // A batch of TM1 samples: the offset from the shortest round trip (the one with the least
  // room for asymmetric delay). nullopt for an empty batch.
  std::optional<SyncResult> add_sync_batch(std::span<const SyncSample> samples);
  // A scan's raw stamp and the host time its reply was received; returns the unwrapped stamp.
  std::uint64_t add_scan(std::uint32_t raw_stamp_ms, std::int64_t host_recv_ns);
  // Call on reconnect: the next stamp is unwrapped near the host-clock prediction, and if it
  // does not fit the estimate (the sensor clock restarted) the estimate is dropped.
  void begin_session();
  void reset();

  bool synchronised() const { return sync_count_ > 0; }  // from TM batches
  bool has_estimate() const { return synchronised() || envelope_count_ > 0 || window_open_; }
  std::int64_t offset_ns() const;  // at the latest sensor time seen
  std::int64_t offset_at(std::uint64_t sensor_ms) const;
  double drift_ppm() const { return drift_ppm_; }
  std::int64_t host_time_ns(std::uint64_t sensor_ms) const;
  std::uint64_t latest_sensor_ms() const { return latest_ms_; }

 private:
  struct Point {
    std::uint64_t sensor_ms;
    std::int64_t offset_ns;
  };
  static constexpr std::size_t kMaxPoints = 64;
  struct Series {  // a ring of points
    std::array<Point, kMaxPoints> points{};
    std::size_t count = 0, next = 0;
    void push(Point p);
    void clear() { count = next = 0; }
    const Point& latest() const { return points[(next + kMaxPoints - 1) % kMaxPoints]; }
    const Point& oldest() const { return points[count < kMaxPoints ? 0 : next]; }
    std::optional<double> slope_ppm(std::uint64_t min_span_ms) const;
  };

  // host_ns: the host time the stamp corresponds to (best guess). The first stamp of a
  // session is unwrapped near the prediction; if it does not fit, the sensor clock restarted
  // and the estimate is reset.
  std::uint64_t unwrap(std::uint32_t raw, std::int64_t host_ns);
  void update_drift();

  Options options_;
  StampUnwrapper unwrapper_;
  bool new_session_ = false;  // unwrap the next stamp near the prediction, check for restart
  Series sync_;        // offsets from TM batches
  Series envelope_;    // window minima of receive - stamp
  std::size_t sync_count_ = 0, envelope_count_ = 0;
  bool window_open_ = false;
  std::uint64_t window_start_ms_ = 0;
  Point window_min_{};
  double drift_ppm_ = 0.0;
  std::uint64_t latest_ms_ = 0;
};

}  // namespace refmap::scip
