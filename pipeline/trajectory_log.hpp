// The trajectory as an append-only log: one writer (the SLAM stage) appends, any thread reads
// the entries published so far while it runs (the map server, checkpoints). Entries live in
// fixed chunks that never move, so readers need no lock and appending never copies the past.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "slam/pose2.hpp"

namespace refmap::pipeline {

// One pose per processed scan (world <- sensor at the scan's first beam).
struct TrajectoryEntry {
  std::uint64_t sequence = 0;
  std::int64_t host_time_ns = 0;
  std::uint64_t sensor_time_ms = 0;
  slam::Pose2 pose;
  bool accepted = false;
};

class TrajectoryLog {
 public:
  static constexpr std::size_t kChunk = 4096;      // ~100 s at 40 Hz
  static constexpr std::size_t kMaxChunks = 8192;  // ~9 days at 40 Hz

  TrajectoryLog() : chunks_(std::make_unique<std::atomic<Chunk*>[]>(kMaxChunks)) {
    ensure_chunk(0);
  }
  ~TrajectoryLog() {
    for (std::size_t i = 0; i < kMaxChunks; ++i) delete chunks_[i].load(std::memory_order_relaxed);
  }
  TrajectoryLog(const TrajectoryLog&) = delete;
  TrajectoryLog& operator=(const TrajectoryLog&) = delete;

  // Writer only. False when the log is full (the entry is not kept).
  bool append(const TrajectoryEntry& entry) {
    const std::size_t n = size_.load(std::memory_order_relaxed);
    if (n >= kChunk * kMaxChunks) return false;
    ensure_chunk(n / kChunk);
    (*chunks_[n / kChunk].load(std::memory_order_relaxed))[n % kChunk] = entry;
    // Prepare the next chunk before it is needed, so a reader never races its creation.
    if (n % kChunk == kChunk / 2) ensure_chunk(n / kChunk + 1);
    size_.store(n + 1, std::memory_order_release);
    return true;
  }

  // Any thread.
  std::size_t size() const { return size_.load(std::memory_order_acquire); }
  // i < size() as read before.
  const TrajectoryEntry& at(std::size_t i) const {
    return (*chunks_[i / kChunk].load(std::memory_order_acquire))[i % kChunk];
  }
  // Entries [from, size()) appended to `out`.
  void copy_to(std::vector<TrajectoryEntry>& out, std::size_t from = 0) const {
    const std::size_t n = size();
    out.reserve(out.size() + (n > from ? n - from : 0));
    for (std::size_t i = from; i < n; ++i) out.push_back(at(i));
  }
  std::vector<TrajectoryEntry> copy() const {
    std::vector<TrajectoryEntry> out;
    copy_to(out);
    return out;
  }

 private:
  using Chunk = std::array<TrajectoryEntry, kChunk>;
  void ensure_chunk(std::size_t c) {
    if (c < kMaxChunks && chunks_[c].load(std::memory_order_relaxed) == nullptr) {
      chunks_[c].store(new Chunk(), std::memory_order_release);
    }
  }

  std::unique_ptr<std::atomic<Chunk*>[]> chunks_;
  std::atomic<std::size_t> size_{0};
};

}  // namespace refmap::pipeline
