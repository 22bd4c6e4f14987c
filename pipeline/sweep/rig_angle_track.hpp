// The rig angle over host time, from the motor's time-stamped readings (issue 7): each beam of a
// scan gets its own angle by linear interpolation, since one angle per scan line is up to ~10 cm
// wrong at 10 m at 10 rpm (notes/dynamixel.md). Fixed capacity, no allocation after construction.
#pragma once

#include <boost/circular_buffer.hpp>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace refmap::pipeline::sweep {

struct RigAngleSample {
  std::int64_t host_time_ns = 0;  // when the motor measured it (host clock)
  double angle_rad = 0.0;         // unwrapped
};

// Where a beam's rig angle comes from: the motor's readings (RigAngleTrack) or a model
// (ConstantRateRigAngle). Host time, ns.
class RigAngleProvider {
 public:
  virtual ~RigAngleProvider() = default;
  // The rig angle at t (unwrapped, rad), or nullopt when it is not known there.
  virtual std::optional<double> angle_at(std::int64_t host_time_ns) const = 0;
  // True once the angle up to t is known (a scan ending at t can be placed).
  virtual bool covers(std::int64_t host_time_ns) const = 0;
};

class RigAngleTrack final : public RigAngleProvider {
 public:
  // `max_gap_ns`: two readings further apart than this are not interpolated between (a reply
  // lost for long, a reconnect): the beams in between get no angle.
  explicit RigAngleTrack(std::size_t capacity = 512, std::int64_t max_gap_ns = 100'000'000);

  // The sample instant of a reading is taken as the middle of its request's round trip: the
  // servo samples somewhere inside it, and the middle bounds the error by half the round trip.
  static std::int64_t sample_time(std::int64_t host_send_ns, std::int64_t host_receive_ns) {
    return host_send_ns + (host_receive_ns - host_send_ns) / 2;
  }

  // Samples must come in time order; one older than the newest is ignored (counted).
  void add(const RigAngleSample& sample);
  // After a reconnect the angle restarts its own count: drop the old track.
  void clear() { samples_.clear(); }

  // Interpolated angle at t, or nullopt when t lies outside the samples or in a gap.
  std::optional<double> angle_at(std::int64_t host_time_ns) const override;
  // True once a sample at or after t exists (a scan ending at t can be placed).
  bool covers(std::int64_t host_time_ns) const override {
    return !samples_.empty() && samples_.back().host_time_ns >= host_time_ns;
  }
  bool empty() const { return samples_.empty(); }
  std::uint64_t out_of_order() const { return out_of_order_; }

 private:
  boost::circular_buffer<RigAngleSample> samples_;
  std::int64_t max_gap_ns_;
  std::uint64_t out_of_order_ = 0;
};

// A rig turning at a known rate, timed by the scanner's own stamps (a replay, refmap-sim without a
// motor): angle = start + rate * (scan stamp - first scan's stamp + beam offset). The sensor clock
// rather than host time makes a replay place every beam the same way however it is fed. Told each
// scan before it is placed; the beam offset is the host time past that scan's first beam.
class ConstantRateRigAngle final : public RigAngleProvider {
 public:
  ConstantRateRigAngle(double rpm, double start_angle_rad);

  // Sets the time origin (angle = start there) to a sensor stamp; without it the first
  // begin_scan() does.
  void anchor(std::uint64_t first_sensor_time_ms) {
    first_ms_ = first_sensor_time_ms;
    started_ = true;
  }
  void begin_scan(std::int64_t host_time_ns, std::uint64_t sensor_time_ms);
  std::optional<double> angle_at(std::int64_t host_time_ns) const override;
  bool covers(std::int64_t) const override { return started_; }
  // The angle at a sensor time (ms since the sensor's epoch) plus an offset (s).
  double angle_at_sensor(std::uint64_t sensor_time_ms, double offset_s) const;
  bool started() const { return started_; }

 private:
  double rate_rad_s_;
  double start_rad_;
  bool started_ = false;
  std::uint64_t first_ms_ = 0;
  std::uint64_t scan_ms_ = 0;
  std::int64_t scan_host_ns_ = 0;
};

}  // namespace refmap::pipeline::sweep
