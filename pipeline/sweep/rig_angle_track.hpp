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

class RigAngleTrack {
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
  std::optional<double> angle_at(std::int64_t host_time_ns) const;
  // True once a sample at or after t exists (a scan ending at t can be placed).
  bool covers(std::int64_t host_time_ns) const {
    return !samples_.empty() && samples_.back().host_time_ns >= host_time_ns;
  }
  bool empty() const { return samples_.empty(); }
  std::uint64_t out_of_order() const { return out_of_order_; }

 private:
  boost::circular_buffer<RigAngleSample> samples_;
  std::int64_t max_gap_ns_;
  std::uint64_t out_of_order_ = 0;
};

}  // namespace refmap::pipeline::sweep
