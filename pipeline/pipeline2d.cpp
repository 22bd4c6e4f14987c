#include "pipeline/pipeline2d.hpp"

#include <algorithm>
#include <chrono>
#include <limits>

#include "pipeline/stage_clock.hpp"
#include "slam/reflection.hpp"
#include "slam/tsd_edit.hpp"

namespace refmap::pipeline {
namespace {

// Pools hold what can be in flight: a full channel plus one scan inside each adjacent stage
// (and one spare), so with Backpressure acquire() never fails.
std::size_t pool_size(const Pipeline2dOptions& o) { return o.queue_capacity + 3; }

}  // namespace

Pipeline2d::Pipeline2d(const Pipeline2dOptions& options, ScanObserver* observer,
                       std::shared_ptr<const SlamState> resume)
    : options_(options),
      observer_(observer),
      raw_pool_(pool_size(options)),
      masked_pool_(pool_size(options)),
      to_prefilter_(options.queue_capacity),
      to_slam_(options.queue_capacity),
      edits_(64),
      commands_(8),
      outcomes_(64),
      resume_(std::move(resume)) {
  points_.reserve(kMaxScanPoints);
  if (resume_) {
    for (const TrajectoryEntry& e : resume_->trajectory) trajectory_.append(e);
    resumed_scans_ = resume_->scans;
    // Serve the resumed map before the first new scan arrives.
    auto snap = std::make_shared<MapSnapshot>();
    snap->version = ++snapshots_;
    snap->scans = resumed_scans_;
    snap->pose = resume_->pose;
    snap->grid = slam::to_occupancy(resume_->grid);
    snapshot_.store(std::move(snap));
  }
  prefilter_thread_ = std::thread([this] { run_prefilter(); });
  slam_thread_ = std::thread([this] { run_slam(); });
}

Pipeline2d::~Pipeline2d() { finish(); }

void Pipeline2d::on_device(const scip::DeviceInfo& device) {
  if (device.params.angular_resolution > 0) geometry_.angular_resolution = device.params.angular_resolution;
  if (device.params.front_step > 0) geometry_.front_step = device.params.front_step;
  if (device.params.dmin_mm > 0) geometry_.dmin_mm = static_cast<std::uint32_t>(device.params.dmin_mm);
  if (device.params.scan_rpm > 0) geometry_.scan_period_s = 60.0 / device.params.scan_rpm;
}

void Pipeline2d::on_scan(const scip::TimedScan& timed) {
  if (finished_.load(std::memory_order_acquire)) return;
  scans_in_.fetch_add(1, std::memory_order_relaxed);
  const bool live = options_.overload == OverloadPolicy::DropOldest;
  // The pools are sized so that with Backpressure a buffer is always free (see pool_size).
  LaserScan* scan = raw_pool_.acquire();
  if (!scan) {
    dropped_no_buffer_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  to_laser_scan(timed.scan, geometry_, sequence_++, timed.host_time_ns, timed.sensor_time_ms, *scan);
  const bool queued = live ? to_prefilter_.push(scan) : to_prefilter_.push_wait(scan);
  if (!queued) raw_pool_.release(scan);
}

template <typename T>
std::optional<T*> Pipeline2d::take(Channel<T*>& channel, BufferPool<T>& pool) {
  if (options_.overload == OverloadPolicy::DropOldest) {
    return channel.pop_newest(options_.live_backlog, [&](T* stale) { pool.release(stale); });
  }
  return channel.pop_wait();
}

void Pipeline2d::run_prefilter() {
  Prefilter2D prefilter(options_.prefilter);
  const bool live = options_.overload == OverloadPolicy::DropOldest;
  while (const auto next = take(to_prefilter_, raw_pool_)) {
    LaserScan* scan = *next;
    const BusyMark busy(prefilter_busy_since_);
    MaskedScan* masked = masked_pool_.acquire();
    if (!masked) {
      dropped_no_buffer_.fetch_add(1, std::memory_order_relaxed);
      raw_pool_.release(scan);
      continue;
    }
    const auto start = std::chrono::steady_clock::now();
    if (options_.filters) {
      prefilter.filter(*scan, *masked);
    } else {
      mask_unfiltered(*scan, options_.prefilter.range_min_m, options_.prefilter.range_max_m, *masked);
    }
    prefilter_latency_.record(elapsed_us(start));
    raw_pool_.release(scan);
    prefiltered_.fetch_add(1, std::memory_order_relaxed);
    const bool queued = live ? to_slam_.push(masked) : to_slam_.push_wait(masked);
    if (!queued) masked_pool_.release(masked);
  }
  to_slam_.close();
}

void Pipeline2d::run_slam() {
  while (const auto next = take(to_slam_, masked_pool_)) {
    MaskedScan* scan = *next;
    const BusyMark busy(slam_busy_since_);
    const auto start = std::chrono::steady_clock::now();
    if (!slam_) {
      // The beam layout is known with the first scan (one allocation, not per scan).
      beams_.angle_min = scan->angle_min_rad;
      beams_.angle_increment = scan->angle_increment_rad;
      beams_.count = scan->beam_count;
      beams_.max_range = options_.slam.max_range;
      slam_ = std::make_unique<slam::TsdSlam2d>(options_.slam, beams_);
      if (resume_ && !slam_->restore(resume_->grid, resume_->pose)) {
        resume_.reset();  // geometry differs from the configuration: start afresh (the
                          // daemon checks this before resuming; see daemon/persistence/checkpoint_store.hpp)
      }
    }
    apply_edits();
    // Into the frame of beam 0 before anything uses the points (the Post-Filter's history too).
    if (options_.deskew && motion_.twist()) deskew(*scan, *motion_.twist());
    points_.clear();
    // Beams through a known mirror show a reflection: not mapped. Tested from where the robot
    // will be (the last pose advanced by the last motion: turning at 40 deg/s, the last pose
    // alone is a degree off).
    const slam::Pose2 last_pose = slam_->pose();
    const slam::Pose2 expected_pose =
        have_previous_pose_ ? last_pose * slam::between(previous_pose_, last_pose) : last_pose;
    std::uint64_t filtered = 0;
    for (const ScanPoint& p : scan->mapping_points()) {
      const Eigen::Vector2f point(p.x_m, p.y_m);
      if (known_.through_mirror(expected_pose, point)) {
        ++filtered;
      } else {
        points_.push_back(point);
      }
    }
    if (filtered > 0) mirror_filtered_.fetch_add(filtered, std::memory_order_relaxed);
    const slam::ScanResult result =
        slam_->process(points_, static_cast<double>(scan->host_time_ns) * 1e-9);
    previous_pose_ = last_pose;
    have_previous_pose_ = true;
    motion_.observe(result.pose, scan->sensor_time_ms, result.accepted && !result.relocalised);
    slam_latency_.record(elapsed_us(start));
    raycast_latency_.record(static_cast<double>(result.raycast_us));
    registration_latency_.record(static_cast<double>(result.registration_us));
    if (result.pushed) push_latency_.record(static_cast<double>(result.push_us));
    if (!result.accepted) rejected_.fetch_add(1, std::memory_order_relaxed);
    record_map_size();
    if (result.wide_search) wide_searches_.fetch_add(1, std::memory_order_relaxed);
    if (result.relocalised && result.accepted) relocalisations_.fetch_add(1, std::memory_order_relaxed);
    const bool lost = slam_->lost();
    track_lost_.store(lost, std::memory_order_relaxed);
    // A jump of the track: an update computed before it no longer fits the map (MapCopy::epoch).
    if ((lost && !was_lost_) || (result.relocalised && result.accepted)) ++epoch_;
    was_lost_ = lost;
    trajectory_.append({scan->sequence, scan->host_time_ns, scan->sensor_time_ms, result.pose,
                        result.accepted});
    if (observer_) observer_->on_scan(*scan, result);
    masked_pool_.release(scan);
    const auto done = slammed_.fetch_add(1, std::memory_order_relaxed) + 1;
    if (options_.snapshot_every_scans > 0 &&
        done % static_cast<std::uint64_t>(options_.snapshot_every_scans) == 0) {
      publish_snapshot();
    }
    if (state_requested_.exchange(false, std::memory_order_acq_rel)) state_.store(make_state());
    serve_map_copy();
  }
  apply_edits();
  if (slam_) {
    reassert_surfaces();  // the last scans may have carved through them (known_objects.hpp)
    publish_snapshot();
  }
}

std::size_t Pipeline2d::apply_pending_edits() {
  if (!finished_.load(std::memory_order_acquire) || !slam_) return 0;
  const auto before = edits_applied_.load(std::memory_order_relaxed);
  apply_edits();
  const auto applied = edits_applied_.load(std::memory_order_relaxed) - before;
  if (applied > 0) publish_snapshot();
  return applied;
}

void Pipeline2d::record_map_size() {
  const slam::TsdGrid& map = slam_->map();
  const std::size_t bytes = map.memory_bytes();
  map_bytes_.store(bytes, std::memory_order_relaxed);
  if (bytes > map_peak_bytes_.load(std::memory_order_relaxed))
    map_peak_bytes_.store(bytes, std::memory_order_relaxed);
  map_tiles_.store(map.allocated_tiles(), std::memory_order_relaxed);
  map_refused_.store(refused_before_reset_ + map.refused_cells(), std::memory_order_relaxed);
  const auto extent = map.explored_extent_m().value_or(std::array<float, 4>{});
  for (std::size_t i = 0; i < extent.size(); ++i)
    map_extent_[i].store(extent[i], std::memory_order_relaxed);
}

std::shared_ptr<SlamState> Pipeline2d::make_state() const {
  if (!slam_) return nullptr;
  auto state = std::make_shared<SlamState>(SlamState{
      resumed_scans_ + slammed_.load(std::memory_order_relaxed), slam_->pose(), slam_->map(), {}});
  trajectory_.copy_to(state->trajectory);
  return state;
}

std::shared_ptr<const SlamState> Pipeline2d::final_state() const {
  if (!finished_.load(std::memory_order_acquire)) return nullptr;
  if (!slam_) return resume_;  // nothing processed: the resumed state is still the state
  return make_state();
}

std::chrono::nanoseconds Pipeline2d::stalled_for() const {
  const std::int64_t now = steady_now_ns();
  std::int64_t longest = 0;
  for (const auto* since : {&prefilter_busy_since_, &slam_busy_since_}) {
    const std::int64_t t = since->load(std::memory_order_relaxed);
    if (t != 0) longest = std::max(longest, now - t);
  }
  return std::chrono::nanoseconds(longest);
}

void Pipeline2d::publish_snapshot() {
  auto snap = std::make_shared<MapSnapshot>();
  snap->version = ++snapshots_;
  snap->scans = resumed_scans_ + slammed_.load(std::memory_order_relaxed);
  snap->pose = slam_->pose();
  snap->grid = slam::to_occupancy(slam_->map());
  snapshot_.store(std::move(snap));
}

void Pipeline2d::finish() {
  if (finished_.exchange(true)) return;
  to_prefilter_.close();
  if (prefilter_thread_.joinable()) prefilter_thread_.join();
  if (slam_thread_.joinable()) slam_thread_.join();
  // A copy_map() waiting for a scan that will not come gets nullptr.
  map_copy_.store(nullptr);
  copies_served_.fetch_add(1, std::memory_order_release);
  copies_served_.notify_all();
}

std::optional<slam::OccupancyGrid> Pipeline2d::occupancy() const {
  if (!slam_) return std::nullopt;
  return slam::to_occupancy(slam_->map());
}

PipelineStats Pipeline2d::stats() const {
  PipelineStats s;
  s.scans_in = scans_in_.load(std::memory_order_relaxed);
  s.dropped_no_buffer = dropped_no_buffer_.load(std::memory_order_relaxed);
  s.refused = to_prefilter_.refused() + to_slam_.refused();
  s.prefilter = {prefiltered_.load(std::memory_order_relaxed), to_prefilter_.depth(),
                 to_prefilter_.dropped(), prefilter_latency_.summary()};
  s.slam = {slammed_.load(std::memory_order_relaxed), to_slam_.depth(), to_slam_.dropped(),
            slam_latency_.summary()};
  s.raycast = raycast_latency_.summary();
  s.registration = registration_latency_.summary();
  s.push = push_latency_.summary();
  s.rejected_registrations = rejected_.load(std::memory_order_relaxed);
  s.wide_searches = wide_searches_.load(std::memory_order_relaxed);
  s.relocalisations = relocalisations_.load(std::memory_order_relaxed);
  s.track_lost = track_lost_.load(std::memory_order_relaxed);
  s.map_edits = edits_applied_.load(std::memory_order_relaxed);
  s.map_edits_refused = edits_.refused() + commands_.refused();
  s.map_resets = resets_.load(std::memory_order_relaxed);
  s.object_updates = object_updates_.load(std::memory_order_relaxed);
  s.mirror_filtered_points = mirror_filtered_.load(std::memory_order_relaxed);
  LiveUpdateStats& u = s.live_updates;
  u.map_copies = map_copies_.load(std::memory_order_relaxed);
  u.updates_applied = updates_applied_.load(std::memory_order_relaxed);
  u.updates_conflicted = updates_conflicted_.load(std::memory_order_relaxed);
  u.updates_dropped = updates_dropped_.load(std::memory_order_relaxed);
  u.cells_applied = cells_applied_.load(std::memory_order_relaxed);
  u.cells_conflicted = cells_conflicted_.load(std::memory_order_relaxed);
  u.cells_pending = cells_pending_.load(std::memory_order_relaxed) + cells_queued_.load(std::memory_order_relaxed);
  u.slices = slices_.load(std::memory_order_relaxed);
  u.surfaces_forced = surfaces_forced_.load(std::memory_order_relaxed);
  u.slice_latency = slice_latency_.summary();
  s.map.bytes = map_bytes_.load(std::memory_order_relaxed);
  s.map.peak_bytes = map_peak_bytes_.load(std::memory_order_relaxed);
  s.map.tiles = map_tiles_.load(std::memory_order_relaxed);
  s.map.refused_cells = map_refused_.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < s.map.extent_m.size(); ++i) {
    s.map.extent_m[i] = map_extent_[i].load(std::memory_order_relaxed);
  }
  s.map.empty = s.map.tiles == 0;
  return s;
}

}  // namespace refmap::pipeline
