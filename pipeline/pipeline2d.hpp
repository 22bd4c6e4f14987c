// The 2D pipeline: driver -> Pre-Filter -> TSD-SLAM -> map snapshots (issue 4).
//
// Each stage runs on its own thread and owns its data; stages talk only through bounded SPSC
// channels of pointers into fixed buffer pools, so the per-scan path neither locks nor
// allocates once running. The driver thread calls on_scan(); it never blocks in live mode
// (DropOldest: a stage that falls behind loses its oldest waiting scans, counted) and waits
// for space in replay (Backpressure: every scan is processed, in order, so a replay is
// lossless and deterministic).
//
// Seams for later issues: a ScanObserver sees every masked scan with the pose SLAM gave it
// (Post-Filter, Loop-Closure: issue 6); map edits will enter through the SLAM stage.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "drivers/scip/client.hpp"
#include "pipeline/buffer_pool.hpp"
#include "pipeline/channel.hpp"
#include "pipeline/latency_histogram.hpp"
#include "pipeline/laser_scan.hpp"
#include "pipeline/masked_scan.hpp"
#include "pipeline/prefilter2d.hpp"
#include "pipeline/scan_conversion.hpp"
#include "slam/occupancy_export.hpp"
#include "slam/tsd_slam2d.hpp"

namespace refmap::pipeline {

enum class OverloadPolicy : std::uint8_t { Backpressure, DropOldest };

struct Pipeline2dOptions {
  PrefilterOptions prefilter;
  slam::TsdSlam2dOptions slam;
  bool filters = true;  // false: echo 1 unfiltered, the baseline a naive mapper produces
  OverloadPolicy overload = OverloadPolicy::Backpressure;
  std::size_t queue_capacity = 8;  // scans per channel
  std::size_t live_backlog = 2;    // DropOldest: scans allowed to wait before dropping
  int snapshot_every_scans = 40;   // publish a map snapshot this often (0: at the end only)
};

// One pose per processed scan (world <- sensor at the scan's first beam).
struct TrajectoryEntry {
  std::uint64_t sequence = 0;
  std::int64_t host_time_ns = 0;
  std::uint64_t sensor_time_ms = 0;
  slam::Pose2 pose;
  bool accepted = false;
};

// A change to the map from outside the SLAM stage (the Post-Filter's map update, issue 6),
// applied by the SLAM thread between two scans, in the order submitted. World frame, metres.
struct MapEdit {
  enum class Kind : std::uint8_t { ForceSurface, ClearRegion };
  static constexpr int kMaxPolygon = 8;
  Kind kind = Kind::ForceSurface;
  Eigen::Vector2f a{0, 0}, b{0, 0}, side_normal{0, 0};  // ForceSurface: segment a -> b
  std::array<Eigen::Vector2f, kMaxPolygon> polygon{};  // ClearRegion: the region's corners
  int polygon_size = 0;
};

// Immutable; published by the SLAM stage, swapped atomically, read by anyone.
struct MapSnapshot {
  std::uint64_t scans = 0;
  slam::Pose2 pose;
  slam::OccupancyGrid grid;
};

// Called on the SLAM thread for every processed scan; must not block.
class ScanObserver {
 public:
  virtual ~ScanObserver() = default;
  virtual void on_scan(const MaskedScan& scan, const slam::ScanResult& result) = 0;
};

struct StageStats {
  std::uint64_t processed = 0;
  std::size_t queue_depth = 0;  // waiting in front of the stage
  std::uint64_t dropped = 0;    // oldest scans dropped in front of the stage (DropOldest)
  LatencySummary latency;
};

struct PipelineStats {
  std::uint64_t scans_in = 0;
  std::uint64_t dropped_no_buffer = 0;  // every buffer in flight (DropOldest only)
  std::uint64_t refused = 0;            // a channel was full (DropOldest only)
  StageStats prefilter, slam;
  LatencySummary raycast, registration, push;
  std::uint64_t rejected_registrations = 0;
  std::uint64_t map_edits = 0;          // applied by the SLAM stage
  std::uint64_t map_edits_refused = 0;  // the edit queue was full
  std::uint64_t dropped_total() const {
    return dropped_no_buffer + refused + prefilter.dropped + slam.dropped;
  }
};

class Pipeline2d : public scip::ScanSink {
 public:
  explicit Pipeline2d(const Pipeline2dOptions& options, ScanObserver* observer = nullptr);
  ~Pipeline2d() override;
  Pipeline2d(const Pipeline2d&) = delete;
  Pipeline2d& operator=(const Pipeline2d&) = delete;

  // Driver thread.
  void on_device(const scip::DeviceInfo& device) override;
  void on_scan(const scip::TimedScan& scan) override;

  // Any one thread (e.g. the Post-Filter's). False if the edit queue is full (counted).
  bool submit_edit(const MapEdit& edit);

  // Closes the input, lets the stages drain, joins them. Idempotent.
  void finish();

  PipelineStats stats() const;
  std::shared_ptr<const MapSnapshot> snapshot() const { return snapshot_.load(); }

  // After finish() only (the SLAM thread owns them while running).
  const std::vector<TrajectoryEntry>& trajectory() const { return trajectory_; }
  std::optional<slam::OccupancyGrid> occupancy() const;

 private:
  void run_prefilter();
  void run_slam();
  void publish_snapshot();
  void apply_edits();
  template <typename T>
  std::optional<T*> take(Channel<T*>& channel, BufferPool<T>& pool);

  Pipeline2dOptions options_;
  ScanObserver* observer_;
  SensorGeometry geometry_;  // driver thread
  std::uint64_t sequence_ = 0;

  BufferPool<LaserScan> raw_pool_;
  BufferPool<MaskedScan> masked_pool_;
  Channel<LaserScan*> to_prefilter_;
  Channel<MaskedScan*> to_slam_;
  Channel<MapEdit> edits_;

  // SLAM stage state (SLAM thread only until finish()).
  std::unique_ptr<slam::TsdSlam2d> slam_;
  std::vector<Eigen::Vector2f> points_;
  std::vector<TrajectoryEntry> trajectory_;

  std::atomic<std::shared_ptr<const MapSnapshot>> snapshot_;
  std::atomic<std::uint64_t> scans_in_{0}, dropped_no_buffer_{0}, prefiltered_{0}, slammed_{0},
      rejected_{0}, edits_applied_{0};
  LatencyHistogram prefilter_latency_, slam_latency_, raycast_latency_, registration_latency_,
      push_latency_;
  std::atomic<bool> finished_{false};
  std::thread prefilter_thread_, slam_thread_;
};

}  // namespace refmap::pipeline
