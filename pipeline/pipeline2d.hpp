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
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "drivers/scip/client.hpp"
#include "pipeline/buffer_pool.hpp"
#include "pipeline/channel.hpp"
#include "pipeline/known_objects.hpp"
#include "pipeline/latency_histogram.hpp"
#include "pipeline/laser_scan.hpp"
#include "pipeline/masked_scan.hpp"
#include "pipeline/prefilter2d.hpp"
#include "pipeline/scan_conversion.hpp"
#include "pipeline/scan_deskew.hpp"
#include "pipeline/trajectory_log.hpp"
#include "slam/map_delta.hpp"
#include "slam/map_update.hpp"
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
  // Live map updates (MapEdit::Kind::ApplyDelta): cells written between two scans at most
  // (config postfilter.update_cells_per_scan; 0: no limit). See docs/map-update.md, "Live".
  std::size_t update_cells_per_scan = 20000;
  // Motion compensation of each scan's sweep (config slam2d.deskew; pipeline/scan_deskew.hpp).
  // Off until a wall thinner than a cell seen from both sides survives it (docs/eval.md,
  // "Deskewed sweeps").
  bool deskew = false;
};

// A change to the map from outside the SLAM stage (the Post-Filter's map update, issue 6),
// applied by the SLAM thread between two scans, in the order submitted. World frame, metres.
struct MapEdit {
  // Reset: forget the map and start a new one at the current sensor position as origin.
  // ApplyObject: the map update of a classified mirror or glass (slam/map_update.hpp), applied
  // whole (after finish(): no scan waits for it).
  // ApplyDelta: a map update computed aside on a copy of the map (copy_map()), applied a slice
  // of cells per scan, cells SLAM wrote since the copy left alone (counted).
  // KnownMirror: stop mapping beams through the mirror a -> b (before its update is computed).
  enum class Kind : std::uint8_t { ForceSurface, ClearRegion, Reset, ApplyObject, ApplyDelta, KnownMirror };
  static constexpr int kMaxPolygon = 8;
  Kind kind = Kind::ForceSurface;
  Eigen::Vector2f a{0, 0}, b{0, 0}, side_normal{0, 0};  // ForceSurface: segment a -> b
  std::array<Eigen::Vector2f, kMaxPolygon> polygon{};  // ClearRegion: the region's corners
  int polygon_size = 0;
  // ApplyObject: built by the Post-Filter's thread, read by the SLAM thread (immutable).
  struct ObjectUpdate {
    slam::ReflectiveObject object;
    std::vector<slam::ObjectObservation> observations;
    slam::MapUpdateOptions options;
    // Mirror: the history's sight lines through it and what was seen directly (issue 15).
    std::vector<slam::SightLine> through;
    std::shared_ptr<const slam::DirectEvidence> direct;
    // The run's mirrors other than this object (slam::MirrorEvidence::mirrors).
    std::vector<slam::MirrorSegment> other_mirrors;
    slam::MirrorEvidence evidence() const { return {through, direct.get(), other_mirrors}; }
  };
  std::shared_ptr<const ObjectUpdate> update;
  // ApplyDelta: built by the Post-Filter's thread against the copy `revision` of `epoch`.
  struct DeltaUpdate {
    std::uint64_t id = 0;        // the submitter's, returned in its UpdateOutcome
    std::uint64_t revision = 0;  // MapCopy::revision it was computed against
    std::uint64_t epoch = 0;     // MapCopy::epoch
    std::vector<slam::CellChange> changes;
    std::vector<slam::ReflectiveObject> mirrors;  // remembered as known mirrors when it starts
    std::vector<slam::ForcedSurface> surfaces;    // its objects' surfaces, forced again at its end
    std::size_t objects = 0;                      // object updates it holds
  };
  std::shared_ptr<const DeltaUpdate> delta;
};

// A copy of the SLAM map for computing an update aside (Post-Filter thread).
struct MapCopy {
  std::uint64_t revision = 0;  // scans processed when it was taken
  // Changes when the map or the track made a jump (a reset, a relocalisation, a lost track):
  // an update computed against an older epoch is dropped whole.
  std::uint64_t epoch = 0;
  slam::TsdGrid grid;
};

// What became of an ApplyDelta (SLAM thread -> the submitter).
struct UpdateOutcome {
  std::uint64_t id = 0;
  std::size_t applied = 0, conflicts = 0;  // cells
  std::size_t erase_conflicts = 0;         // of conflicts, cells it would have reset
  bool dropped = false;                    // epoch changed: nothing applied
  std::uint64_t scans_in_flight = 0;       // scans between the copy and the last slice
};

// The live map updates (ApplyDelta), for status and /metrics.
struct LiveUpdateStats {
  std::uint64_t map_copies = 0;       // copy_map() served
  std::uint64_t updates_applied = 0;  // deltas finished
  std::uint64_t updates_conflicted = 0;  // of those, with a conflict on a cell it resets (recomputed)
  std::uint64_t updates_dropped = 0;  // epoch changed since the copy
  std::uint64_t cells_applied = 0, cells_conflicted = 0;
  std::size_t cells_pending = 0;  // of the delta in progress and those queued behind it
  std::uint64_t slices = 0;       // scans that applied part of a delta
  std::uint64_t surfaces_forced = 0;  // known surfaces forced again (pipeline/known_objects.hpp)
  LatencySummary slice_latency;   // time per slice
};

// Immutable; published by the SLAM stage, swapped atomically, read by anyone.
struct MapSnapshot {
  std::uint64_t version = 0;  // 1, 2, ... per publication
  std::uint64_t scans = 0;    // processed when it was taken
  slam::Pose2 pose;
  slam::OccupancyGrid grid;
};

// The SLAM stage's whole state: what a checkpoint stores and a resume starts from.
struct SlamState {
  std::uint64_t scans = 0;  // processed scans, resumed runs included
  slam::Pose2 pose;
  slam::TsdGrid grid;
  std::vector<TrajectoryEntry> trajectory;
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

// The 2D map's size: it grows with the area seen (slam/tsd_grid.hpp).
struct MapSizeStats {
  std::size_t bytes = 0;       // tiles plus tile table now
  std::size_t peak_bytes = 0;  // largest so far (a reset frees the map)
  std::size_t tiles = 0;
  std::uint64_t refused_cells = 0;  // cell updates the memory cap refused, resets included
  // Allocated partitions in world metres {x_min, y_min, x_max, y_max}; all 0 while empty.
  std::array<float, 4> extent_m{};
  bool empty = true;
};

struct PipelineStats {
  std::uint64_t scans_in = 0;
  std::uint64_t dropped_no_buffer = 0;  // every buffer in flight (DropOldest only)
  std::uint64_t refused = 0;            // a channel was full (DropOldest only)
  StageStats prefilter, slam;
  LatencySummary raycast, registration, push;
  std::uint64_t rejected_registrations = 0;
  std::uint64_t wide_searches = 0;    // scans whose local registration failed or was ambiguous
  std::uint64_t relocalisations = 0;  // scans whose pose the wide search found
  bool track_lost = false;            // the SLAM stage has lost its track (slam2d.lost_after_*)
  std::uint64_t map_edits = 0;          // applied by the SLAM stage
  std::uint64_t map_edits_refused = 0;  // the edit queue was full
  std::uint64_t map_resets = 0;
  std::uint64_t object_updates = 0;  // ApplyObject edits applied
  // Points of new scans dropped because their beam passed through a known mirror (what lies
  // there is a reflection, also when the mirror itself returned no echo).
  std::uint64_t mirror_filtered_points = 0;
  LiveUpdateStats live_updates;
  MapSizeStats map;
  std::uint64_t dropped_total() const {
    return dropped_no_buffer + refused + prefilter.dropped + slam.dropped;
  }
};

class Pipeline2d : public scip::ScanSink {
 public:
  // `resume`: continue from a checkpointed state (its map, pose and trajectory).
  explicit Pipeline2d(const Pipeline2dOptions& options, ScanObserver* observer = nullptr,
                      std::shared_ptr<const SlamState> resume = nullptr);
  ~Pipeline2d() override;
  Pipeline2d(const Pipeline2d&) = delete;
  Pipeline2d& operator=(const Pipeline2d&) = delete;

  // Driver thread.
  void on_device(const scip::DeviceInfo& device) override;
  void on_scan(const scip::TimedScan& scan) override;

  // The Post-Filter's thread only (the single producer of its queue). False if the edit queue
  // is full (counted).
  bool submit_edit(const MapEdit& edit);
  // The Post-Filter's thread: a copy of the map after the scan in progress (blocks until the
  // SLAM thread has taken it, one grid copy there); nullptr once finished or before the first
  // scan. Its UpdateOutcomes come back through take_outcome() (same thread). Never from a
  // thread the SLAM thread may wait for (a lossless Post-Filter stage's): refmapd defers the
  // updates of a lossless run to its end.
  std::shared_ptr<const MapCopy> copy_map();
  std::optional<UpdateOutcome> take_outcome() { return outcomes_.try_pop(); }
  bool finished() const { return finished_.load(std::memory_order_acquire); }
  // The command thread only (the HTTP server's POST /reset): a queue of its own, so that each
  // single-producer queue has exactly one producer. Applied after the map edits waiting.
  bool submit_command(const MapEdit& edit);

  // Closes the input, lets the stages drain, joins them. Idempotent.
  void finish();
  // After finish(): applies the edits submitted since (e.g. the Post-Filter's last run at the
  // end of a replay) on the calling thread and publishes a final snapshot. Returns how many.
  std::size_t apply_pending_edits();

  PipelineStats stats() const;
  std::shared_ptr<const MapSnapshot> snapshot() const { return snapshot_.load(); }

  // Any thread, while running: the poses so far.
  const TrajectoryLog& trajectory_log() const { return trajectory_; }
  std::vector<TrajectoryEntry> trajectory() const { return trajectory_.copy(); }

  // Heartbeat for the service watchdog: how long the busiest stage has been working on its
  // current scan (zero when every stage is waiting for input). A wedged stage makes it grow
  // without bound; an idle pipeline (no scanner) stays at zero.
  std::chrono::nanoseconds stalled_for() const;

  // Checkpoints. request_state() asks the SLAM stage to publish a copy of its state after the
  // scan it is on (or the next one); state() is the newest published copy (nullptr before).
  // After finish(), final_state() reads the stage's state directly.
  void request_state() { state_requested_.store(true, std::memory_order_release); }
  std::shared_ptr<const SlamState> state() const { return state_.load(); }
  std::shared_ptr<const SlamState> final_state() const;

  // After finish() only (the SLAM thread owns the map while running).
  std::optional<slam::OccupancyGrid> occupancy() const;

 private:
  void run_prefilter();
  void run_slam();
  void publish_snapshot();
  std::shared_ptr<SlamState> make_state() const;
  void apply_edits();
  void record_map_size();  // SLAM thread: the map's size into the stats
  void apply_edit(const MapEdit& edit);
  void reassert_surfaces();
  // SLAM thread: starts a delta, or continues the one in progress, within `budget` cells;
  // returns the cells visited.
  std::size_t start_delta(std::shared_ptr<const MapEdit::DeltaUpdate> delta, std::size_t budget);
  std::size_t continue_delta(std::size_t budget);
  void finish_delta(bool dropped);
  void serve_map_copy();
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
  Channel<MapEdit> edits_;     // producer: the Post-Filter
  Channel<MapEdit> commands_;  // producer: the command (HTTP) thread
  Channel<UpdateOutcome> outcomes_;  // producer: the SLAM thread; consumer: the Post-Filter's

  // Live updates (SLAM thread): the delta in progress, and the epoch (see MapCopy).
  std::shared_ptr<const MapEdit::DeltaUpdate> delta_;
  std::size_t delta_next_ = 0;
  UpdateOutcome delta_outcome_;
  std::uint64_t epoch_ = 0;
  bool was_lost_ = false;
  std::atomic<bool> copy_requested_{false};
  std::atomic<std::uint64_t> copies_served_{0};  // waited on by copy_map()
  std::atomic<std::shared_ptr<const MapCopy>> map_copy_;
  std::atomic<std::uint64_t> updates_applied_{0}, updates_conflicted_{0}, updates_dropped_{0},
      cells_applied_{0}, cells_conflicted_{0}, slices_{0}, map_copies_{0},
      surfaces_forced_{0};
  std::atomic<std::size_t> cells_pending_{0};
  std::atomic<std::size_t> cells_queued_{0};  // submitted, not started (Post-Filter adds, SLAM takes)
  LatencyHistogram slice_latency_;

  // SLAM stage state (SLAM thread only until finish()).
  std::unique_ptr<slam::TsdSlam2d> slam_;
  slam::BeamGeometry beams_;
  std::shared_ptr<const SlamState> resume_;
  std::uint64_t resumed_scans_ = 0;
  std::uint64_t snapshots_ = 0;
  std::vector<Eigen::Vector2f> points_;
  KnownObjects known_;                                 // SLAM thread
  slam::Pose2 previous_pose_;                          // SLAM thread: the pose before the last
  bool have_previous_pose_ = false;
  MotionEstimate motion_;                              // SLAM thread: for deskew
  TrajectoryLog trajectory_;

  std::atomic<std::shared_ptr<const MapSnapshot>> snapshot_;
  std::atomic<std::shared_ptr<const SlamState>> state_;
  std::atomic<bool> state_requested_{false};
  // steady_clock ns since epoch when the stage took its current scan; 0 while it waits.
  std::atomic<std::int64_t> prefilter_busy_since_{0}, slam_busy_since_{0};
  std::atomic<std::uint64_t> scans_in_{0}, dropped_no_buffer_{0}, prefiltered_{0}, slammed_{0},
      rejected_{0}, wide_searches_{0}, relocalisations_{0}, edits_applied_{0}, resets_{0},
      object_updates_{0}, mirror_filtered_{0};
  // Written by the SLAM thread after each scan and edit (record_map_size()), read by stats().
  std::atomic<std::size_t> map_bytes_{0}, map_peak_bytes_{0}, map_tiles_{0};
  std::atomic<std::uint64_t> map_refused_{0};
  std::uint64_t refused_before_reset_ = 0;  // SLAM thread
  std::array<std::atomic<float>, 4> map_extent_{};
  LatencyHistogram prefilter_latency_, slam_latency_, raycast_latency_, registration_latency_,
      push_latency_;
  std::atomic<bool> finished_{false};
  std::atomic<bool> track_lost_{false};
  std::thread prefilter_thread_, slam_thread_;
};

}  // namespace refmap::pipeline
