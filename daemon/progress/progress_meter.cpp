#include "daemon/progress/progress_meter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace refmap::daemon::progress {

namespace {

std::string printf_string(const char* format, auto... args) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, format, args...);
  return buffer;
}

// Decimal prefixes, chosen by the total so that both numbers share one.
struct ByteScale {
  double divisor;
  const char* name;
};
ByteScale byte_scale(double total) {
  if (total >= 1e9) return {1e9, "GB"};
  if (total >= 1e6) return {1e6, "MB"};
  return {1e3, "kB"};
}

std::string rate_text(double scans, double elapsed_s) {
  if (!(elapsed_s > 0.0)) return "- scans/s";
  const double rate = scans / elapsed_s;
  return printf_string(rate < 100.0 ? "%.1f scans/s" : "%.0f scans/s", rate);
}

}  // namespace

std::string format_duration(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  if (s >= 3600) return printf_string("%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  return printf_string("%ld:%02ld", s / 60, s % 60);
}

ProgressMeter::ProgressMeter(std::string label, ProgressUnit unit, double total, double start_s,
                             double min_interval_s)
    : label_(std::move(label)),
      unit_(unit),
      total_(total),
      start_s_(start_s),
      min_interval_s_(min_interval_s),
      last_shown_s_(start_s) {}

std::string ProgressMeter::amount(double done) const {
  if (total_ <= 0.0) {
    if (unit_ == ProgressUnit::Scans) return printf_string("%.0f scans", done);
    const ByteScale b = byte_scale(done);
    return printf_string("%.1f %s", done / b.divisor, b.name);
  }
  const double shown = std::min(done, total_);
  const int percent = static_cast<int>(std::floor(100.0 * shown / total_));
  if (unit_ == ProgressUnit::Scans) {
    return printf_string("%.0f/%.0f scans %d%%", shown, total_, percent);
  }
  const ByteScale b = byte_scale(total_);
  return printf_string("%.1f/%.1f %s %d%%", shown / b.divisor, total_ / b.divisor, b.name, percent);
}

std::string ProgressMeter::line(const ProgressState& state, double now_s) const {
  const double elapsed = now_s - start_s_;
  std::string text = label_ + ": " + amount(state.done) + " " +
                     rate_text(static_cast<double>(state.scans), elapsed);
  if (total_ <= 0.0) return text;
  // The time left at the mean pace so far (of the total's unit, which may not be scans).
  if (!(state.done > 0.0) || !(elapsed > 0.0)) return text + " ETA -:--";
  const double left = std::max(0.0, total_ - state.done) * elapsed / state.done;
  return text + " ETA " + format_duration(left);
}

std::optional<std::string> ProgressMeter::update(const ProgressState& state, double now_s) {
  if (now_s - last_shown_s_ < min_interval_s_) return std::nullopt;
  last_shown_s_ = now_s;
  return line(state, now_s);
}

std::string ProgressMeter::final_line(const ProgressState& state, double now_s) const {
  const double elapsed = now_s - start_s_;
  return label_ + ": " + amount(state.done) + " " +
         rate_text(static_cast<double>(state.scans), elapsed) + " in " + format_duration(elapsed);
}

}  // namespace refmap::daemon::progress
