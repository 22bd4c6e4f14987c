#include "daemon/progress_report.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <system_error>

namespace refmap::daemon {

namespace {

double file_size_or_zero(const std::string& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  return ec ? 0.0 : static_cast<double>(size);
}

}  // namespace

ReplayProgress::ReplayProgress(const ReplayScanSource& replay, bool loop)
    : replay_(replay),
      loop_(loop),
      // A looping replay has no end to count towards: its scans and rate only.
      line_("replay", loop ? progress::ProgressUnit::Scans : progress::ProgressUnit::Bytes,
            loop ? 0.0 : file_size_or_zero(replay.input())) {}

progress::ProgressState ReplayProgress::state() const {
  const std::uint64_t scans = replay_.scans();
  return {loop_ ? static_cast<double>(scans) : static_cast<double>(replay_.bytes_read()), scans};
}

FinalRunLog::FinalRunLog(std::string what, double start_s, double interval_s)
    : what_(std::move(what)), start_s_(start_s), interval_s_(interval_s), last_s_(start_s) {}

std::optional<std::string> FinalRunLog::poll(const pipeline::RunProgress::Reading& r,
                                             double now_s) {
  if (now_s - last_s_ < interval_s_) return std::nullopt;
  last_s_ = now_s;
  char text[256];
  const double elapsed = now_s - start_s_;
  if (r.step == nullptr) {  // before the run proper: the queued input is stored first
    std::snprintf(text, sizeof text, "refmapd: %s: storing the last input, %.0f s so far",
                  what_.c_str(), elapsed);
  } else if (r.total > 0) {
    const double percent = std::floor(100.0 * static_cast<double>(std::min(r.done, r.total)) /
                                      static_cast<double>(r.total));
    std::snprintf(text, sizeof text, "refmapd: %s: %s, %llu/%llu %s (%.0f%%), %.0f s so far",
                  what_.c_str(), r.step, static_cast<unsigned long long>(r.done),
                  static_cast<unsigned long long>(r.total), r.unit, percent, elapsed);
  } else {
    std::snprintf(text, sizeof text, "refmapd: %s: %s, %.0f s so far", what_.c_str(), r.step,
                  elapsed);
  }
  return std::string(text);
}

std::string FinalRunLog::done_line(double now_s) const {
  char text[160];
  std::snprintf(text, sizeof text, "refmapd: %s: done in %.1f s", what_.c_str(), now_s - start_s_);
  return text;
}

FinalRunWatch::FinalRunWatch(std::string what, const pipeline::RunProgress& progress,
                             double interval_s)
    : progress_(progress),
      origin_(std::chrono::steady_clock::now()),
      log_(std::move(what), 0.0, interval_s) {
  thread_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    // Polled a few times per interval, so that a line is at most a fraction of it late.
    const auto period = std::chrono::milliseconds(100);
    while (!wake_.wait_for(lock, period, [this] { return stop_; })) {
      if (const auto line = log_.poll(progress_.read(), now_s())) spdlog::info("{}", *line);
    }
  });
}

FinalRunWatch::~FinalRunWatch() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  spdlog::info("{}", log_.done_line(now_s()));
}

double FinalRunWatch::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
}

}  // namespace refmap::daemon
