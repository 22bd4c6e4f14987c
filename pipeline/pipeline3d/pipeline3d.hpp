// The 3D pipeline (issue 7): the spun scanner's scans -> sweeps -> 3D Pre-Filter -> OctoMap ->
// snapshots, beside the 2D pipeline and feeding it.
//
//   driver thread: on_scan() decides from the rig angle whether the scan plane is near
//     horizontal and, if so, hands the scan (mirrored when the rig is upside down) to the 2D
//     pipeline, whose trajectory then localises the sweeps; every scan goes on to
//   the sweep thread: per-beam rig angles (motor readings or the constant-rate model) and robot
//     poses (the 2D trajectory, interpolated, or a fixed pose) -> SweepAssembler -> Prefilter3d;
//   the map thread: OccupancyMap3d::insert_sweep with the mapping echoes -> Post-Filter hook ->
//     Map3dSnapshot, published atomically like the 2D MapSnapshot.
//
// Stages own their data and talk through bounded SPSC channels of pooled buffers: no locks and
// no allocation per scan once running (PCL allocates inside the Pre-Filter, once per sweep:
// docs/prefilter3d.md, "Memory and allocation"; publishing a snapshot allocates it). Overload:
// Backpressure (replay) processes everything in order and is deterministic (same input, same
// .bt bytes); DropOldest (live) never blocks the driver and counts what it drops.
//
// No PCL or OctoMap header here: the daemon and the HTTP server include this one.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "drivers/motor/motor.hpp"
#include "drivers/scip/client.hpp"
#include "pipeline/latency_histogram.hpp"
#include "pipeline/loop_closure.hpp"
#include "pipeline/masked_scan.hpp"  // EchoLabel
#include "pipeline/pipeline2d.hpp"   // OverloadPolicy
#include "pipeline/postfilter3d/postfilter3d.hpp"  // no PCL, no OctoMap
#include "pipeline/prefilter3d/prefilter3d_options.hpp"
#include "pipeline/sweep/sweep_assembler.hpp"
#include "pipeline/trajectory_log.hpp"
#include "slam/map3d/occupancy_map3d.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline {

// Where each beam's rig angle comes from.
enum class RigAngleSource : std::uint8_t {
  Motor,         // the motor's time-stamped readings (drivers/motor), interpolated per beam
  ConstantRate,  // a known rate from the first scan's sensor stamp (replays, refmap-sim without --motor-pty)
};

// Where the robot is during a sweep.
enum class Localisation : std::uint8_t {
  HorizontalLines,  // the 2D pipeline's trajectory, fed with the near-horizontal scan lines
  Fixed,            // the robot stands at fixed_pose
};

struct Pipeline3dOptions {
  sweep::SweepOptions sweep;
  sweep::RigExtrinsics rig;
  prefilter3d::PreFilter3dOptions prefilter;
  bool filters = true;  // false: every echo in range to the map, the baseline a naive mapper builds
  slam3d::Map3dOptions map;

  RigAngleSource angle_source = RigAngleSource::Motor;
  double constant_rpm = 10.0;              // ConstantRate: rig speed (rpm, [-120, 120], not 0)
  double constant_start_angle_rad = 0.0;   // ConstantRate: rig angle at the first scan (rad, [-2pi, 2pi])

  Localisation localisation = Localisation::HorizontalLines;
  // Scans whose plane is within this of horizontal (rig angle near 0 or pi, taken at the scan's
  // middle beam) go to the 2D pipeline; near pi the scanner is upside down and the scan's beam
  // order is mirrored about the front step. At 10 rpm the rig turns 1.5 deg per scan. (deg, [0.1, 45])
  double horizontal_window_deg = 2.0;
  slam::Pose2 fixed_pose;  // Fixed: the robot's pose (world frame)
  // HorizontalLines: how long a sweep waits (wall time) for the 2D trajectory to reach a scan
  // already handed to the 2D pipeline; after that its beams take the newest pose (counted).
  // (ms, [1, 60000])
  int pose_wait_ms = 5000;

  OverloadPolicy overload = OverloadPolicy::Backpressure;
  std::size_t queue_capacity = 64;   // scans in front of the sweep thread ([4, 4096])
  std::size_t live_scan_backlog = 48;  // DropOldest: scans allowed to wait there ([1, queue_capacity))
  std::size_t sweep_queue_capacity = 2;  // filtered sweeps in front of the map thread ([1, 16])
  int snapshot_every_sweeps = 1;     // publish a snapshot this often (0: at the end only; [0, 1000])

  // The 3D Post-Filter (pipeline/postfilter3d): sweep history in the world frame, run on a
  // Loop-Closure trigger over the sweep origins, when the robot stops (the first sweep from a
  // viewpoint the history had, key_sweeps.hpp), on request_postfilter() and at finish(), its
  // map update applied to the OctoMap (Backpressure/replay: at finish() only, for determinism).
  bool postfilter = true;  // only with filters
  postfilter3d::PostFilter3dOptions postfilter_options{};
  // Over the sweep origins (one pose per sweep): min_pose_gap counts sweeps here.
  LoopClosureOptions loop_closure{0.5, 10, 1.0, 0.05, 1 << 12};

  // Empty when valid, else "pipeline3d.<field> = <value>: ..." (or the nested group's message:
  // sweep.*, rig.*, prefilter3d.*, map3d.*).
  std::string validate() const;
};

// A classified mirror or pane, plain data for JSON (world frame, m).
struct Object3dInfo {
  int id = 0;
  std::string kind;  // "mirror", "glass", "unknown"
  float confidence = 0.0f;
  std::array<Eigen::Vector3f, 4> corners{};
  Eigen::Vector3f normal{1.0f, 0.0f, 0.0f};  // towards the sensor that saw it
  float width_m = 0.0f, height_m = 0.0f;
  struct VoteValue {
    std::string vote;  // "mirror", "glass", "abstain"
    float value = 0.0f;  // intensity factor f; back-projection fitness (m^2); variation share
  };
  VoteValue intensity_factor, backprojection, variation;
  std::uint64_t sweeps_seen = 1;  // sweeps it was found in (after merging across sweeps)
  std::int64_t last_sweep = 0;    // index of the newest of them
};

// One point of a sweep's filtered cloud.
struct CloudPoint3 {
  float x = 0.0f, y = 0.0f, z = 0.0f;  // world (m)
  float intensity = 0.0f;              // raw
  EchoLabel label = EchoLabel::kValid;  // valid / surface / affected (invalid ones are left out)
};

// The whole map's encodings, tens of milliseconds each on a map of a few sweeps (the OctoMap
// binary, the occupied leaf centres): the map thread makes them only for a publication someone
// asked for (Pipeline3d::request_map_parts) and always for the final one. A snapshot nobody asked
// for carries the newest ones made before it: `version` says which snapshot they belong to.
enum Map3dPart : unsigned {
  kMap3dBinary = 1u,    // octomap_bt: GET /api/v1/map3d.bt
  kMap3dOccupied = 2u,  // occupied (and the map's memory): cloud.pcd?source=map, status, metrics, live
  kMap3dAllParts = 3u,
};

template <typename T>
struct Map3dEncoded {
  std::shared_ptr<const T> value;  // null until first made
  std::uint64_t version = 0;       // the snapshot it was made for (0: never)
};

// Immutable; published by the map thread, swapped atomically, read by anyone.
struct Map3dSnapshot {
  std::uint64_t version = 0;  // 1, 2, ... per publication
  std::uint64_t sweeps = 0;   // inserted when it was taken
  std::int64_t sweep_index = 0;             // half-turn index of the latest sweep
  Eigen::Vector3d sweep_origin{0, 0, 0};    // its optical centre (world)
  std::int64_t sweep_end_ns = 0;            // host time of its last beam
  std::vector<CloudPoint3> cloud;           // the latest sweep's filtered cloud
  std::vector<Object3dInfo> objects;
  double resolution_m = 0.0;
  std::uint64_t postfilter_runs = 0;
  bool final = false;  // the last one (after finish()): every part is fresh, none will follow
  // Made on request (above).
  Map3dEncoded<std::string> octomap_bt;                    // OccupancyMap3d::to_bt(), live tree not pruned
  Map3dEncoded<std::vector<Eigen::Vector3f>> occupied;     // the map's occupied voxel centres
  std::size_t memory_bytes = 0;  // the OctoMap's, measured with `occupied`

  // Whether `part` (one Map3dPart) was made for this very snapshot.
  bool fresh(Map3dPart part) const {
    return (part == kMap3dBinary ? octomap_bt.version : occupied.version) == version;
  }
  std::size_t occupied_voxels() const { return occupied.value ? occupied.value->size() : 0; }
};

struct Pipeline3dStats {
  std::uint64_t scans_in = 0;
  std::uint64_t scans_dropped = 0;    // DropOldest: oldest scans dropped, input refused, no buffer
  std::uint64_t sweeps = 0;           // filtered and inserted
  std::uint64_t sweeps_dropped = 0;   // DropOldest: sweeps dropped in front of the map thread
  std::size_t scan_queue_depth = 0;
  std::size_t pending_scans = 0;      // waiting for an angle or a pose
  LatencySummary assembly;    // per scan (us)
  LatencySummary prefilter;   // per sweep (us)
  LatencySummary insertion;   // per sweep (us)
  LatencySummary postfilter;  // per run (us)
  LatencySummary handoff;     // per sweep (us): the filtered sweep built for the map thread
  LatencySummary publish;     // per snapshot (us), the encodings it was asked for included
  std::uint64_t binary_encodings = 0;    // snapshots that carried a newly made .bt
  std::uint64_t occupied_encodings = 0;  // ... newly made occupied centres
  sweep::SweepCounters sweep_counters;
  // Summed over all sweeps.
  std::uint64_t echoes = 0, out_of_range = 0, robot_body = 0, outliers = 0, surface = 0,
                affected = 0, valid = 0, invalid = 0, objects = 0;
  // Motor.
  std::uint64_t motor_readings = 0;
  std::uint64_t motor_readings_dropped = 0;  // the channel to the sweep thread was full
  std::uint64_t motor_sessions = 0;          // session changes seen (the angle track restarts)
  std::uint64_t scans_without_angle = 0;     // no reading ever covered them: dropped
  // Localisation.
  std::uint64_t horizontal_forwarded = 0;  // scans handed to the 2D pipeline
  std::uint64_t horizontal_mirrored = 0;   // of them, upside down (beam order mirrored)
  std::uint64_t pose_timeouts = 0;         // scans placed with the newest pose after pose_wait_ms
  std::uint64_t pose_extrapolated = 0;     // scans past the trajectory's end at finish() (newest pose)
  std::uint64_t postfilter_runs = 0;
  std::uint64_t loop_closures = 0;       // Loop-Closure triggers over the sweep origins
  std::uint64_t postfilter_objects = 0;  // classified by the last run
  // Echoes whose beam went through a mirror of the last run: not mapped (known_mirrors3d.hpp).
  std::uint64_t known_mirror_echoes = 0;
  std::uint64_t sweeps_not_kept = 0;  // from a viewpoint the history had: not stored (key_sweeps.hpp)
  std::uint64_t stop_runs = 0;        // Post-Filter runs because the robot stopped (live)
  // From a viewpoint the history had, kept anyway (and run on): a surface no run had explained
  std::uint64_t evidence_sweeps = 0;
  postfilter3d::MapUpdate3dStats map_update;  // of the last run
  std::size_t history_bytes = 0;              // the Post-Filter's sweep history
  std::size_t map_bytes = 0;                  // the OctoMap
};

class Pipeline3d : public scip::ScanSink {
 public:
  // Called on the map thread after each publication; must not block (e.g. the live WebSocket's
  // fan-out).
  using SnapshotListener = std::function<void(const std::shared_ptr<const Map3dSnapshot>&)>;

  // `motor`: required with RigAngleSource::Motor (its single consumer is this pipeline), else
  //   ignored (may be null). Not started or stopped here.
  // `horizontal_sink`: the 2D pipeline (may be null); called from the driver thread only, so
  //   it must not also be fed by the driver directly.
  // `poses`: the 2D pipeline's trajectory (HorizontalLines); null: fixed_pose is used.
  // Throws std::invalid_argument when options.validate() fails or the motor is missing.
  Pipeline3d(const Pipeline3dOptions& options, motor::RotatingRigMotor* motor,
             scip::ScanSink* horizontal_sink, const TrajectoryLog* poses,
             SnapshotListener listener = {});
  ~Pipeline3d() override;
  Pipeline3d(const Pipeline3d&) = delete;
  Pipeline3d& operator=(const Pipeline3d&) = delete;

  // Driver thread. on_scan never blocks in DropOldest, waits for space in Backpressure. The
  // horizontal sink receives on_device and on_link too.
  void on_device(const scip::DeviceInfo& device) override;
  void on_link(scip::LinkState state) override;
  void on_scan(const scip::TimedScan& scan) override;

  // Closes the input, lets the stages drain (the last sweep is emitted), runs the final
  // Post-Filter and publishes a final snapshot. Idempotent. Call it before finishing the 2D
  // pipeline: the last sweeps wait for its trajectory.
  void finish();

  // Any thread: asks the map thread to run the Post-Filter after its current sweep (POST
  // /api/v1/postfilter). In Backpressure the run waits for finish().
  void request_postfilter() { postfilter_requested_.store(true, std::memory_order_release); }

  // Any thread: the next publication (after the sweep in progress) makes these Map3dParts,
  // at most once per publication however often asked (GET /api/v1/map3d.bt, a status read...).
  void request_map_parts(unsigned parts) { map_parts_requested_.fetch_or(parts, std::memory_order_acq_rel); }

  std::shared_ptr<const Map3dSnapshot> snapshot() const { return snapshot_.load(); }
  Pipeline3dStats stats() const;
  const Pipeline3dOptions& options() const { return options_; }

  // Heartbeat for the service watchdog: how long the busier thread has been on its current item.
  std::chrono::nanoseconds stalled_for() const;

  // After finish() only: the map itself (the map thread owns it while running).
  const slam3d::OccupancyMap3d* map() const;
  // Any thread: the step of the 3D Post-Filter run going on (issue 17: a long final run is logged).
  const RunProgress& postfilter_progress() const { return postfilter_progress_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Pipeline3dOptions options_;
  std::atomic<std::shared_ptr<const Map3dSnapshot>> snapshot_;
  std::atomic<bool> postfilter_requested_{false};
  std::atomic<unsigned> map_parts_requested_{0};
  std::atomic<bool> finished_{false};
  RunProgress postfilter_progress_;  // written by the map thread's Post-Filter runs
};

}  // namespace refmap::pipeline
