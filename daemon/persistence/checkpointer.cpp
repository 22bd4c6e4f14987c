#include "daemon/persistence/checkpointer.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <memory>

namespace refmap::persistence {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Not the per-scan path: a modest poll rate is plenty while waiting for the state copy.
constexpr auto kStatePoll = std::chrono::milliseconds(20);

}  // namespace

std::string CheckpointOptions::validate() const {
  if (directory.empty()) return "checkpoint.directory: must not be empty";
  if (!std::isfinite(interval_s) || !(interval_s == 0.0 || (interval_s >= 1.0 && interval_s <= 86400.0))) {
    return fmt::format("checkpoint.interval_s: {} s is outside 0 (shutdown only) or 1 .. 86400", interval_s);
  }
  if (!std::isfinite(state_timeout_s) || state_timeout_s < 0.1 || state_timeout_s > 600.0) {
    return fmt::format("checkpoint.state_timeout_s: {} s is outside 0.1 .. 600", state_timeout_s);
  }
  return {};
}

Checkpointer::Checkpointer(CheckpointOptions options, ObjectsProvider objects,
                           nlohmann::json extra_metadata)
    : options_(std::move(options)),
      store_(options_.directory),
      objects_(std::move(objects)),
      extra_metadata_(std::move(extra_metadata)) {}

Checkpointer::~Checkpointer() { stop(); }

void Checkpointer::start(pipeline::Pipeline2d& pipeline) {
  if (thread_.joinable()) return;
  store_.remove_temporaries();
  thread_ = std::thread([this, &pipeline] { run(pipeline); });
}

void Checkpointer::request_now() {
  {
    std::lock_guard lock(mutex_);
    requested_ = true;
  }
  wake_.notify_all();
}

void Checkpointer::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::uint64_t Checkpointer::change_key(const pipeline::Pipeline2d& pipeline) {
  // Both only grow, so their sum changes whenever the state does.
  const pipeline::PipelineStats s = pipeline.stats();
  return s.slam.processed + s.map_edits;
}

void Checkpointer::run(pipeline::Pipeline2d& pipeline) {
  const bool periodic = options_.interval_s > 0.0;
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(periodic ? options_.interval_s : 0.0));
  auto due = Clock::now() + interval;
  std::unique_lock lock(mutex_);
  while (!stop_) {
    const auto woken = [&] { return stop_ || requested_; };
    if (periodic) {
      wake_.wait_until(lock, due, woken);
    } else {
      wake_.wait(lock, woken);
    }
    if (stop_) break;
    if (!requested_ && Clock::now() < due) continue;  // spurious
    requested_ = false;
    lock.unlock();
    checkpoint_running(pipeline);
    due = Clock::now() + interval;
    lock.lock();
  }
}

void Checkpointer::checkpoint_running(pipeline::Pipeline2d& pipeline) {
  const std::uint64_t key = change_key(pipeline);
  if (key == last_key_) {
    std::lock_guard lock(stats_mutex_);
    ++stats_.skipped;
    return;
  }
  // One request at a time: the stage serves it after its next scan, however long that takes.
  const bool renewed = !pending_;
  if (renewed) {
    // A weak reference: the old copy (a whole map) is not kept alive while waiting.
    before_ = pipeline.state();
    pending_key_ = key;
    pending_ = true;
    pipeline.request_state();
  }
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                         renewed ? options_.state_timeout_s : 0.0));
  std::shared_ptr<const pipeline::SlamState> state;
  std::unique_lock lock(mutex_);
  while (!stop_) {
    state = pipeline.state();
    if (state && (before_.expired() || state != before_.lock())) break;
    state.reset();
    if (Clock::now() >= deadline) break;
    wake_.wait_for(lock, kStatePoll, [&] { return stop_; });
  }
  const bool stopping = stop_;
  lock.unlock();
  if (!state) {
    // The stage publishes after its next scan and none arrived (no scanner): the request
    // stays pending for the next round, and the shutdown checkpoint reads the state directly.
    std::lock_guard stats_lock(stats_mutex_);
    if (stopping) return;
    if (renewed) {
      ++stats_.timeouts;
      stats_.last_error =
          fmt::format("the SLAM stage published no state within {} s", options_.state_timeout_s);
    } else {
      ++stats_.skipped;
    }
    return;
  }
  pending_ = false;
  before_.reset();
  // The copy holds at least what had changed when it was asked for.
  if (write(*state)) last_key_ = pending_key_;
}

bool Checkpointer::final(const pipeline::Pipeline2d& pipeline) {
  stop();
  const std::shared_ptr<const pipeline::SlamState> state = pipeline.final_state();
  const std::uint64_t key = change_key(pipeline);
  if (!state || key == last_key_) {
    std::lock_guard lock(stats_mutex_);
    ++stats_.skipped;
    return true;
  }
  if (!write(*state)) return false;
  last_key_ = key;
  return true;
}

bool Checkpointer::write(const pipeline::SlamState& state) {
  const std::int64_t now = unix_now_ns();
  const nlohmann::json objects = objects_ ? objects_() : nlohmann::json::array();
  const Expected<WriteReport> report =
      store_.write(state, objects, checkpoint_metadata(state, now, extra_metadata_));
  std::lock_guard lock(stats_mutex_);
  if (!report) {
    ++stats_.failures;
    stats_.last_error = report.error().message;
    spdlog::error("checkpoint: {}", report.error().message);
    return false;
  }
  ++stats_.written;
  stats_.last_bytes = report->bytes;
  stats_.last_duration_ms = report->duration_ms;
  stats_.last_unix_ns = now;
  stats_.last_scans = state.scans;
  stats_.last_error.clear();
  spdlog::debug("checkpoint: {} scans, {} bytes in {:.1f} ms", state.scans, report->bytes,
                report->duration_ms);
  return true;
}

CheckpointerStats Checkpointer::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

}  // namespace refmap::persistence
