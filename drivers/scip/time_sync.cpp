#include "drivers/scip/time_sync.hpp"

#include <cmath>
#include <cstdlib>

namespace refmap::scip {
namespace {

constexpr std::uint64_t kHalfModulus = kStampModulus / 2;

std::int64_t to_ns(std::uint64_t ms) { return static_cast<std::int64_t>(ms) * kNsPerMs; }

}  // namespace

std::uint64_t StampUnwrapper::unwrap(std::uint32_t raw) {
  const std::uint64_t r = raw & (kStampModulus - 1);
  if (!started_) {
    started_ = true;
    last_ = r;
    return last_;
  }
  const std::uint64_t delta = (r - (last_ & (kStampModulus - 1))) & (kStampModulus - 1);
  if (delta < kHalfModulus) {
    last_ += delta;
  } else if (last_ >= kStampModulus - delta) {
    last_ -= kStampModulus - delta;  // a small step back (jitter, a re-sent scan)
  } else {
    last_ += delta;  // before the first wrap a step back below zero cannot be: forward
  }
  return last_;
}

std::uint64_t StampUnwrapper::unwrap_near(std::uint32_t raw, std::uint64_t expected_ms) {
  const std::uint64_t r = raw & (kStampModulus - 1);
  std::uint64_t best = (expected_ms & ~(kStampModulus - 1)) + r;
  auto distance = [&](std::uint64_t c) { return c > expected_ms ? c - expected_ms : expected_ms - c; };
  if (best >= kStampModulus && distance(best - kStampModulus) < distance(best)) {
    best -= kStampModulus;
  } else if (distance(best + kStampModulus) < distance(best)) {
    best += kStampModulus;
  }
  started_ = true;
  last_ = best;
  return last_;
}

void ClockEstimator::Series::push(Point p) {
  points[next] = p;
  next = (next + 1) % kMaxPoints;
  if (count < kMaxPoints) ++count;
}

// Least-squares slope of offset over sensor time; ns per ms is ppm.
std::optional<double> ClockEstimator::Series::slope_ppm(std::uint64_t min_span_ms) const {
  if (count < 2 || latest().sensor_ms < oldest().sensor_ms + min_span_ms) return std::nullopt;
  const Point& origin = oldest();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double x = static_cast<double>(points[i].sensor_ms) - static_cast<double>(origin.sensor_ms);
    const double y = static_cast<double>(points[i].offset_ns - origin.offset_ns);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double n = static_cast<double>(count);
  const double den = n * sxx - sx * sx;
  if (den <= 0) return std::nullopt;
  return (n * sxy - sx * sy) / den;
}

ClockEstimator::ClockEstimator() : ClockEstimator(Options{}) {}
ClockEstimator::ClockEstimator(Options options) : options_(options) {}

void ClockEstimator::reset() {
  unwrapper_.reset();
  new_session_ = false;
  sync_.clear();
  envelope_.clear();
  sync_count_ = envelope_count_ = 0;
  window_open_ = false;
  drift_ppm_ = 0.0;
  latest_ms_ = 0;
}

void ClockEstimator::begin_session() {
  new_session_ = true;
  // A window must not straddle the gap: its minimum would mix two sessions' latencies.
  if (window_open_) {
    envelope_.push(window_min_);
    ++envelope_count_;
    window_open_ = false;
  }
}

std::uint64_t ClockEstimator::unwrap(std::uint32_t raw, std::int64_t host_ns) {
  if (!new_session_ || !has_estimate()) {
    new_session_ = false;
    return unwrapper_.unwrap(raw);
  }
  new_session_ = false;
  const std::int64_t predicted_ms = (host_ns - offset_ns()) / kNsPerMs;
  const std::uint64_t s =
      unwrapper_.unwrap_near(raw, predicted_ms > 0 ? static_cast<std::uint64_t>(predicted_ms) : 0);
  const std::int64_t observed = host_ns - to_ns(s);
  if (std::llabs(observed - offset_at(s)) > options_.restart_tolerance_ns) {
    reset();
    return unwrapper_.unwrap(raw);
  }
  return s;
}

std::optional<SyncResult> ClockEstimator::add_sync_batch(std::span<const SyncSample> samples) {
  if (samples.empty()) return std::nullopt;
  // Shortest round trip: the least room for asymmetric delay (spec 3.20 assumes t1 == t2).
  std::size_t chosen = 0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].round_trip_ns() < samples[chosen].round_trip_ns()) chosen = i;
  }
  SyncResult result;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const SyncSample& q = samples[i];
    const std::int64_t mid = q.host_send_ns + q.round_trip_ns() / 2;
    const std::uint64_t s = unwrap(q.sensor_ms, mid);
    if (i == chosen) {
      result = SyncResult{chosen, mid - to_ns(s), q.round_trip_ns(), s};
    }
    if (s > latest_ms_) latest_ms_ = s;
  }
  sync_.push(Point{result.sensor_ms, result.offset_ns});
  ++sync_count_;
  update_drift();
  return result;
}

std::uint64_t ClockEstimator::add_scan(std::uint32_t raw_stamp_ms, std::int64_t host_recv_ns) {
  const std::uint64_t s = unwrap(raw_stamp_ms, host_recv_ns);
  if (s > latest_ms_) latest_ms_ = s;
  const Point p{s, host_recv_ns - to_ns(s)};
  if (!window_open_) {
    window_open_ = true;
    window_start_ms_ = s;
    window_min_ = p;
  } else if (s >= window_start_ms_ + options_.envelope_window_ms || s < window_start_ms_) {
    envelope_.push(window_min_);
    ++envelope_count_;
    window_start_ms_ = s;
    window_min_ = p;
    update_drift();
  } else if (p.offset_ns < window_min_.offset_ns) {
    window_min_ = p;
  }
  return s;
}

void ClockEstimator::update_drift() {
  std::optional<double> d = sync_.slope_ppm(options_.min_drift_span_ms);
  if (!d) d = envelope_.slope_ppm(options_.min_drift_span_ms);
  if (d && std::abs(*d) <= options_.max_drift_ppm) drift_ppm_ = *d;
}

std::int64_t ClockEstimator::offset_at(std::uint64_t sensor_ms) const {
  Point anchor;
  if (sync_count_ > 0) {
    anchor = sync_.latest();
  } else if (envelope_count_ > 0) {
    anchor = envelope_.latest();
  } else if (window_open_) {
    anchor = window_min_;
  } else {
    return 0;
  }
  const double dt_ms = static_cast<double>(sensor_ms) - static_cast<double>(anchor.sensor_ms);
  return anchor.offset_ns + static_cast<std::int64_t>(std::llround(drift_ppm_ * dt_ms));
}

std::int64_t ClockEstimator::offset_ns() const { return offset_at(latest_ms_); }

std::int64_t ClockEstimator::host_time_ns(std::uint64_t sensor_ms) const {
  return to_ns(sensor_ms) + offset_at(sensor_ms);
}

}  // namespace refmap::scip
