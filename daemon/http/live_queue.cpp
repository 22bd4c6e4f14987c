#include "daemon/http/live_queue.hpp"

namespace refmap::daemon::http {

LiveQueue::Push LiveQueue::push(FrameKind kind, Frame frame) {
  switch (kind) {
    case FrameKind::kControl:
      break;
    case FrameKind::kMap:
    case FrameKind::kObjects:
    case FrameKind::kMap3d:
    case FrameKind::kTrajectory:
    case FrameKind::kStatus:
      // Replace the waiting one (never the one being written).
      for (std::size_t i = in_flight_ ? 1 : 0; i < frames_.size(); ++i) {
        if (frames_[i].kind == kind) {
          frames_[i].frame = std::move(frame);
          return Push::kQueued;
        }
      }
      break;
    case FrameKind::kEvent:
      if (events_ >= max_events_) {
        ++drops_;
        ++drops_total_;
        return drops_ > drop_limit_ ? Push::kTooSlow : Push::kDropped;
      }
      ++events_;
      break;
  }
  frames_.push_back({kind, std::move(frame)});
  return Push::kQueued;
}

const LiveQueue::Frame* LiveQueue::next() {
  if (in_flight_ || frames_.empty()) return nullptr;
  in_flight_ = true;
  return &frames_.front().frame;
}

std::uint64_t LiveQueue::written() {
  if (!in_flight_ || frames_.empty()) return 0;
  if (frames_.front().kind == FrameKind::kEvent) --events_;
  frames_.pop_front();
  in_flight_ = false;
  if (!frames_.empty() || drops_ == 0) return 0;
  const std::uint64_t report = drops_;
  drops_ = 0;
  return report;
}

void LiveQueue::clear_waiting() {
  const std::size_t keep = in_flight_ ? 1 : 0;
  while (frames_.size() > keep) {
    if (frames_.back().kind == FrameKind::kEvent) --events_;
    frames_.pop_back();
  }
}

}  // namespace refmap::daemon::http
