// What refmapd publishes on its Foxglove channels, and when (docs/foxglove.md). Driven by the
// live map server's tick on the server thread: scans as they are drained from the LiveFeed, the
// map, trajectory, objects and 3D snapshots as they change. Live clients get scans paced at
// http.live_scan_rate_hz and state at http.live_map_rate_hz (as /api/v1/live); a recorder
// (an MCAP file) gets every scan. Nothing is encoded that nobody takes.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "daemon/api_backend.hpp"
#include "daemon/http/api_router.hpp"
#include "daemon/http/foxglove_channels.hpp"
#include "daemon/http/foxglove_hub.hpp"
#include "daemon/live_feed.hpp"
#include "pipeline/trajectory_log.hpp"

namespace refmap::daemon::http::foxglove {

// Takes every message, unpaced (an MCAP recording). Server thread.
class MessageSink {
 public:
  virtual ~MessageSink() = default;
  virtual void write(Channel channel, std::int64_t time_ns, const std::string& payload) = 0;
};

// Scan times are the steady host clock; Foxglove shows wall-clock time. One offset, taken once,
// maps the first to the second so that the run's messages keep their spacing.
class WallClock {
 public:
  WallClock();
  std::int64_t from_steady(std::int64_t steady_ns) const { return steady_ns + offset_ns_; }
  std::int64_t now() const;

 private:
  std::int64_t offset_ns_;
};

class FoxglovePublisher {
 public:
  using Clock = std::chrono::steady_clock;
  FoxglovePublisher(const HttpOptions& options, ApiRouter& router,
                    const pipeline::TrajectoryLog* trajectory, FoxgloveHub& hub);

  // Every message from now on also goes to `sink` (nullptr: none); it must outlive the publisher.
  void set_recorder(MessageSink* sink) { recorder_ = sink; }
  bool active() const { return recorder_ != nullptr || hub_.has_clients(); }

  void on_scan(const LiveScanFrame& frame, Clock::time_point now);
  void tick(Clock::time_point now);
  // The final state (end of run): map, trajectory, objects and 3D map, unpaced, to the recorder
  // and the clients.
  void flush();

 private:
  void publish(Channel channel, std::int64_t time_ns, const std::string& payload, bool live);
  bool wanted(Channel channel) const { return recorder_ != nullptr || hub_.subscribed(channel); }
  void publish_map();
  void publish_transforms();
  void publish_trajectory(bool force);
  void publish_objects();
  void publish_3d();
  std::int64_t state_time() const;

  const HttpOptions& options_;
  ApiRouter& router_;
  ApiBackend& backend_;
  const pipeline::TrajectoryLog* trajectory_;
  FoxgloveHub& hub_;
  MessageSink* recorder_ = nullptr;
  WallClock clock_;

  Clock::time_point scan_time_{}, state_time_point_{};
  std::int64_t last_scan_ns_ = -1;  // wall clock, of the newest scan
  const pipeline::MapSnapshot* map_sent_ = nullptr;
  std::uint64_t map_version_sent_ = 0;
  std::vector<slam::Pose2> poses_;  // the trajectory copied so far (published as transforms)
  std::size_t poses_sent_ = 0;
  std::uint64_t objects_version_sent_ = 0;
  std::shared_ptr<const pipeline::Map3dSnapshot> map3d_sent_, cloud_sent_;
};

}  // namespace refmap::daemon::http::foxglove
