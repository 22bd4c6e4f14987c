// Masked scans from the SLAM stage to the live map server (GET /api/v1/scan, WebSocket "scan"
// frames). The SLAM thread copies each scan into a preallocated frame and pushes its pointer
// into a bounded SPSC ring; it never waits: when the server has not drained the ring the scan
// is dropped and counted. The server thread drains on its own timer. No locks, no allocation.
#pragma once

#include <atomic>
#include <cstdint>

#include "pipeline/buffer_pool.hpp"
#include "pipeline/channel.hpp"
#include "pipeline/masked_scan.hpp"
#include "pipeline/pipeline2d.hpp"
#include "slam/pose2.hpp"

namespace refmap::daemon {

struct LiveScanFrame {
  pipeline::MaskedScan scan;
  slam::Pose2 pose;  // world <- sensor, as SLAM gave it
  bool accepted = false;
};

class LiveFeed : public pipeline::ScanObserver {
 public:
  explicit LiveFeed(std::size_t capacity = 8) : pool_(capacity + 1), ring_(capacity) {}

  // SLAM thread.
  void on_scan(const pipeline::MaskedScan& scan, const slam::ScanResult& result) override {
    LiveScanFrame* frame = pool_.acquire();
    if (!frame) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    frame->scan = scan;
    frame->pose = result.pose;
    frame->accepted = result.accepted;
    if (!ring_.push(frame)) {
      pool_.release(frame);
      dropped_.fetch_add(1, std::memory_order_relaxed);
    }
  }

  // Consumer thread (one): calls f(const LiveScanFrame&) for each waiting frame, oldest first;
  // returns how many.
  template <typename F>
  std::size_t drain(F&& f) {
    std::size_t n = 0;
    while (const auto frame = ring_.try_pop()) {
      f(static_cast<const LiveScanFrame&>(**frame));
      pool_.release(*frame);
      ++n;
    }
    return n;
  }

  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  pipeline::BufferPool<LiveScanFrame> pool_;
  pipeline::Channel<LiveScanFrame*> ring_;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace refmap::daemon
