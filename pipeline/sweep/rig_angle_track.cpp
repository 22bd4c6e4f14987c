#include "pipeline/sweep/rig_angle_track.hpp"

#include <algorithm>
#include <numbers>

namespace refmap::pipeline::sweep {

RigAngleTrack::RigAngleTrack(std::size_t capacity, std::int64_t max_gap_ns)
    : samples_(std::max<std::size_t>(capacity, 2)), max_gap_ns_(max_gap_ns) {}

void RigAngleTrack::add(const RigAngleSample& sample) {
  if (!samples_.empty() && sample.host_time_ns <= samples_.back().host_time_ns) {
    ++out_of_order_;
    return;
  }
  samples_.push_back(sample);
}

std::optional<double> RigAngleTrack::angle_at(std::int64_t t) const {
  if (samples_.empty() || t < samples_.front().host_time_ns || t > samples_.back().host_time_ns) {
    return std::nullopt;
  }
  // First sample at or after t.
  const auto after = std::lower_bound(samples_.begin(), samples_.end(), t,
                                      [](const RigAngleSample& s, std::int64_t v) { return s.host_time_ns < v; });
  if (after->host_time_ns == t) return after->angle_rad;
  const auto before = after - 1;
  const std::int64_t span = after->host_time_ns - before->host_time_ns;
  if (span > max_gap_ns_) return std::nullopt;
  const double f = static_cast<double>(t - before->host_time_ns) / static_cast<double>(span);
  return before->angle_rad + f * (after->angle_rad - before->angle_rad);
}

ConstantRateRigAngle::ConstantRateRigAngle(double rpm, double start_angle_rad)
    : rate_rad_s_(rpm * 2.0 * std::numbers::pi / 60.0), start_rad_(start_angle_rad) {}

void ConstantRateRigAngle::begin_scan(std::int64_t host_time_ns, std::uint64_t sensor_time_ms) {
  if (!started_) {
    first_ms_ = sensor_time_ms;
    started_ = true;
  }
  scan_ms_ = sensor_time_ms;
  scan_host_ns_ = host_time_ns;
}

double ConstantRateRigAngle::angle_at_sensor(std::uint64_t sensor_time_ms, double offset_s) const {
  // Signed: a stamp before the first (a reordered scan) turns the angle back.
  const double since_s = (static_cast<double>(sensor_time_ms) - static_cast<double>(first_ms_)) * 1e-3;
  return start_rad_ + rate_rad_s_ * (since_s + offset_s);
}

std::optional<double> ConstantRateRigAngle::angle_at(std::int64_t host_time_ns) const {
  if (!started_) return std::nullopt;
  return angle_at_sensor(scan_ms_, static_cast<double>(host_time_ns - scan_host_ns_) * 1e-9);
}

}  // namespace refmap::pipeline::sweep
