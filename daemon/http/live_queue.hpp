// One WebSocket client's outgoing frames: the policy that keeps a slow client from slowing
// anyone. Pure (no I/O), server thread only.
//
// - Event frames (pose, scan) are bounded: when `max_events` wait, a new one is dropped and
//   counted. When the queue runs empty again the client has caught up and is told how many it
//   missed ({"type":"dropped","frames":N}).
// - State frames (map, objects, map3d, trajectory, status) are never dropped: a new one replaces the waiting one of the
//   same kind, so at most one of each waits.
// - Control frames (hello, dropped) are always queued.
// - More than `drop_limit` drops without catching up in between: the client is too slow.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

namespace refmap::daemon::http {

// kTrajectory: the Foxglove trajectory (the whole path, state like the map). kStatus: the
// status document, state too (the newest replaces the waiting one).
enum class FrameKind : std::uint8_t { kControl, kMap, kObjects, kEvent, kMap3d, kTrajectory, kStatus };

class LiveQueue {
 public:
  using Frame = std::shared_ptr<const std::string>;

  LiveQueue(std::size_t max_events, std::uint64_t drop_limit)
      : max_events_(max_events), drop_limit_(drop_limit) {}

  enum class Push : std::uint8_t { kQueued, kDropped, kTooSlow };
  Push push(FrameKind kind, Frame frame);

  // The writer: the frame to send next (it stays at the front, "in flight", until
  // written()), or nullptr when nothing waits or a write is already in flight.
  const Frame* next();
  // The in-flight frame went out. Returns the number of drops to report now that the queue
  // ran empty (0: nothing to report); the caller queues the "dropped" frame.
  std::uint64_t written();

  // Drops everything that is not in flight (closing).
  void clear_waiting();

  bool empty() const { return frames_.empty(); }
  bool in_flight() const { return in_flight_; }
  FrameKind front_kind() const { return frames_.front().kind; }  // the one next() gave; not empty()
  std::size_t waiting_events() const { return events_; }
  std::uint64_t drops_unreported() const { return drops_; }
  std::uint64_t drops_total() const { return drops_total_; }

 private:
  struct Entry {
    FrameKind kind;
    Frame frame;
  };
  std::deque<Entry> frames_;
  std::size_t max_events_;
  std::uint64_t drop_limit_;
  std::size_t events_ = 0;  // event frames in frames_
  bool in_flight_ = false;
  std::uint64_t drops_ = 0;  // since the client last caught up
  std::uint64_t drops_total_ = 0;
};

}  // namespace refmap::daemon::http
