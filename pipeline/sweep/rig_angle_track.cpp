#include "pipeline/sweep/rig_angle_track.hpp"

#include <algorithm>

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

}  // namespace refmap::pipeline::sweep
