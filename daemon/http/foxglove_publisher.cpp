#include "daemon/http/foxglove_publisher.hpp"

#include "daemon/http/foxglove_messages.hpp"

namespace refmap::daemon::http::foxglove {

namespace {

std::chrono::nanoseconds period(double hz) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / hz));
}

std::int64_t ns_since_epoch(auto time_point) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(time_point.time_since_epoch())
      .count();
}

}  // namespace

WallClock::WallClock()
    : offset_ns_(ns_since_epoch(std::chrono::system_clock::now()) -
                 ns_since_epoch(std::chrono::steady_clock::now())) {}

std::int64_t WallClock::now() const { return ns_since_epoch(std::chrono::system_clock::now()); }

FoxglovePublisher::FoxglovePublisher(const HttpOptions& options, ApiRouter& router,
                                     const pipeline::TrajectoryLog* trajectory, FoxgloveHub& hub)
    : options_(options),
      router_(router),
      backend_(router.backend()),
      trajectory_(trajectory),
      hub_(hub) {}

void FoxglovePublisher::publish(Channel channel, std::int64_t time_ns, const std::string& payload,
                                bool live) {
  if (recorder_ != nullptr) recorder_->write(channel, time_ns, payload);
  // Kept by the hub even without clients: state for whoever subscribes later.
  if (live) hub_.publish(channel, time_ns, std::make_shared<const std::string>(payload));
}

std::int64_t FoxglovePublisher::state_time() const {
  return last_scan_ns_ >= 0 ? last_scan_ns_ : clock_.now();
}

void FoxglovePublisher::on_scan(const LiveScanFrame& frame, Clock::time_point now) {
  const std::int64_t t = clock_.from_steady(frame.scan.host_time_ns);
  last_scan_ns_ = t;
  const bool live = hub_.has_clients() && now - scan_time_ >= period(options_.live_scan_rate_hz);
  if (!live && recorder_ == nullptr) return;
  if (live) scan_time_ = now;
  for (int echo = 0; echo < kScanEchoChannels; ++echo) {
    const Channel c = scan_channel(echo);
    if (recorder_ != nullptr || (live && hub_.subscribed(c))) {
      publish(c, t, laser_scan_message(frame.scan, echo, t), live);
    }
  }
}

void FoxglovePublisher::tick(Clock::time_point now) {
  if (!active()) return;
  const bool state_due = now - state_time_point_ >= period(options_.live_map_rate_hz);
  if (state_due) state_time_point_ = now;
  try {
    publish_transforms();
    if (state_due) {
      publish_map();
      publish_trajectory(false);
    }
    publish_objects();
    publish_3d();
  } catch (const std::exception&) {
    // A backend that throws loses this tick's state, not the server.
  }
}

void FoxglovePublisher::flush() {
  try {
    publish_transforms();
    publish_map();
    publish_trajectory(true);
    publish_objects();
    publish_3d();
  } catch (const std::exception&) {
  }
}

void FoxglovePublisher::publish_map() {
  MapEncodings* map = router_.map();
  if (map == nullptr || map->empty()) return;
  if (map_sent_ == &map->snapshot() && map_version_sent_ == map->snapshot().version) return;
  map_sent_ = &map->snapshot();
  map_version_sent_ = map->snapshot().version;
  const std::int64_t t = state_time();
  publish(Channel::kMap, t, grid_message(map->snapshot().grid, t), true);
}

// map -> base_link of each new pose: every one to the recorder, the newest to the clients (one
// per tick: a replay at speed adds many). base_link -> laser goes with it.
void FoxglovePublisher::publish_transforms() {
  if (trajectory_ == nullptr) return;
  const std::size_t n = trajectory_->size();
  if (n == poses_.size()) return;
  for (std::size_t i = poses_.size(); i < n; ++i) {
    const pipeline::TrajectoryEntry& e = trajectory_->at(i);
    poses_.push_back(e.pose);
    const std::int64_t t = clock_.from_steady(e.host_time_ns);
    if (recorder_ != nullptr) {
      recorder_->write(Channel::kTransforms, t, robot_transform_message(e.pose, t));
      recorder_->write(Channel::kTransforms, t, laser_transform_message(t));
    }
    if (i + 1 == n) {
      auto laser = std::make_shared<const std::string>(laser_transform_message(t));
      hub_.keep_static_transform(t, laser);
      if (hub_.subscribed(Channel::kTransforms)) hub_.publish(Channel::kTransforms, t, laser);
      hub_.publish(Channel::kTransforms, t,
                   std::make_shared<const std::string>(robot_transform_message(e.pose, t)));
    }
  }
}

void FoxglovePublisher::publish_trajectory(bool force) {
  if (trajectory_ == nullptr) return;
  if (poses_.size() == poses_sent_ && !force) return;
  if (poses_.empty()) return;
  poses_sent_ = poses_.size();
  const std::int64_t t = state_time();
  const std::string message = trajectory_message(poses_, t);
  // A recording has every pose on /tf already; the whole path once, at the end, not once a second.
  if (force && recorder_ != nullptr) recorder_->write(Channel::kTrajectory, t, message);
  hub_.publish(Channel::kTrajectory, t, std::make_shared<const std::string>(message));
}

void FoxglovePublisher::publish_objects() {
  const std::uint64_t version = backend_.objects_version();
  if (version == 0 || version == objects_version_sent_) return;
  objects_version_sent_ = version;
  const std::int64_t t = state_time();
  publish(Channel::kObjects, t, scene_update_message(backend_.objects(), t), true);
}

void FoxglovePublisher::publish_3d() {
  if (!backend_.map3d_enabled()) return;
  // The occupied centres are made only on request (docs/pipeline3d.md, "Snapshots").
  if (wanted(Channel::kMap3d)) backend_.request_map3d(pipeline::kMap3dOccupied);
  auto snapshot = backend_.map3d();
  if (!snapshot) return;
  const std::int64_t t = clock_.from_steady(snapshot->sweep_end_ns);
  if (snapshot != cloud_sent_) {
    cloud_sent_ = snapshot;
    publish(Channel::kSweep, t, sweep_message(snapshot->cloud, t), true);
  }
  if (snapshot != map3d_sent_ && snapshot->fresh(pipeline::kMap3dOccupied) &&
      snapshot->occupied.value) {
    map3d_sent_ = snapshot;
    publish(Channel::kMap3d, t, cloud_message(*snapshot->occupied.value, t), true);
  }
}

}  // namespace refmap::daemon::http::foxglove
