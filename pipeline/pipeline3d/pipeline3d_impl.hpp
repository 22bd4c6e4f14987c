// Internals of the 3D stage (pipeline3d.hpp), shared by its two sources: pipeline3d.cpp (the
// driver and sweep threads, the public interface) and pipeline3d_map.cpp (the map thread).
// Not installed, not included elsewhere.
#pragma once

#include <algorithm>
#include <boost/circular_buffer.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "pipeline/buffer_pool.hpp"
#include "pipeline/channel.hpp"
#include "pipeline/pipeline3d/key_sweeps.hpp"
#include "pipeline/pipeline3d/trajectory_poses.hpp"
#include "pipeline/postfilter3d/known_mirrors3d.hpp"
#include "pipeline/prefilter3d/prefilter3d.hpp"
#include "pipeline/scan_conversion.hpp"
#include "pipeline/stage_clock.hpp"

namespace refmap::pipeline::stage3d {

constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min();

// One motor reading as the sweep thread needs it.
struct AngleSample {
  std::int64_t host_time_ns = 0;
  double angle_rad = 0.0;
  std::uint32_t session = 0;
};

// A pre-filtered sweep on its way to the map thread (pooled; its vectors keep their capacity).
struct FilteredSweep {
  std::int64_t index = 0;
  std::int64_t start_ns = 0, end_ns = 0;
  Eigen::Vector3d origin{0, 0, 0};
  std::vector<Eigen::Vector3f> mapping;  // echoes to insert
  std::vector<CloudPoint3> cloud;        // valid / surface / affected, for the snapshot
  std::vector<Object3dInfo> objects;     // the Pre-Filter's
  // For the Post-Filter's history (only when it runs).
  bool for_history = false;
  sweep::Sweep sweep;
  prefilter3d::Prefilter3dResult result;
  std::vector<Eigen::Vector3d> line_origins;
};

// Plain data of an object for the snapshot: a Pre-Filter object of one sweep, a classified one.
Object3dInfo info_of(const prefilter3d::Object3d& o, std::int64_t sweep_index);
Object3dInfo info_of(const postfilter3d::Classified3d& o);

// The same object seen again (a Pre-Filter object of a later sweep): centres within 0.3 m and
// normals within ~10 degrees. The Post-Filter merges properly; this only keeps the live list short.
bool same_object(const Object3dInfo& a, const Object3dInfo& b);

}  // namespace refmap::pipeline::stage3d

namespace refmap::pipeline {

struct Pipeline3d::Impl {
  Impl(Pipeline3d& owner, const Pipeline3dOptions& o, motor::RotatingRigMotor* m,
       scip::ScanSink* sink, const TrajectoryLog* log, SnapshotListener l);

  // Driver thread.
  void drain_motor();
  std::optional<double> driver_angle(const scip::TimedScan& timed, double offset_s) const;
  void forward_horizontal(const scip::TimedScan& timed);

  // Sweep thread.
  void run_sweeps();
  enum class Urgency : std::uint8_t { kNormal, kFull, kFinal };
  bool place_front(Urgency urgency);
  void place(const LaserScan& scan);
  void on_sweep(const sweep::Sweep& sweep);
  void drain_readings();
  std::int64_t scan_end_ns(const LaserScan& scan) const {
    return scan.host_time_ns +
           static_cast<std::int64_t>(std::llround(
               ((scan.beam_count - 1) * scan.beam_time_increment_s + options.rig.clock_offset_s) *
               1e9));
  }
  const sweep::RobotPoseSource& pose_source() const {
    return trajectory ? static_cast<const sweep::RobotPoseSource&>(*trajectory) : fixed;
  }
  const sweep::RigAngleProvider& angle_provider() const {
    return options.angle_source == RigAngleSource::Motor
               ? static_cast<const sweep::RigAngleProvider&>(track)
               : constant;
  }

  // Map thread.
  void run_map();
  void run_postfilter();
  bool add_to_history(const stage3d::FilteredSweep& f);
  bool shows_unexplained_object(const stage3d::FilteredSweep& f);
  void publish(bool final = false);

  Pipeline3d& owner;
  Pipeline3dOptions options;
  motor::RotatingRigMotor* motor;
  scip::ScanSink* horizontal_sink;
  SnapshotListener listener;
  const bool live;
  const bool use_postfilter;

  // --- driver thread ---
  SensorGeometry geometry;
  std::uint64_t sequence = 0;
  scip::Scan mirrored;  // the upside-down scan, beam order mirrored (capacity kept)
  sweep::ConstantRateRigAngle driver_rate;
  bool have_first = false;
  std::array<stage3d::AngleSample, 2> recent{};  // the two newest motor readings (extrapolation)
  int recent_count = 0;
  std::uint32_t driver_session = 0;
  bool driver_session_known = false;
  double horizontal_window_rad;

  // --- channels and pools ---
  std::size_t pending_capacity;
  BufferPool<LaserScan> scan_pool;
  Channel<LaserScan*> scans;
  Channel<stage3d::AngleSample> readings;
  BufferPool<stage3d::FilteredSweep> sweep_pool;
  Channel<stage3d::FilteredSweep*> sweeps;
  std::atomic<std::uint64_t> first_sensor_ms{0};
  std::atomic<std::int64_t> last_forwarded_ns{
      stage3d::kNever};  // host time of the newest forwarded scan

  // --- sweep thread ---
  sweep::RigAngleTrack track;
  sweep::ConstantRateRigAngle constant;
  std::optional<TrajectoryPoses> trajectory;
  sweep::FixedPose fixed;
  sweep::SweepAssembler assembler;
  prefilter3d::Prefilter3d prefilter;
  boost::circular_buffer<LaserScan*> pending;
  std::uint32_t track_session = 0;
  bool track_session_known = false;
  std::int64_t gave_up_target = stage3d::kNever;  // a pose wait for this far already timed out
  double prefilter_us_in_add = 0.0;               // the Pre-Filter's share of the current add()

  // --- map thread ---
  slam3d::OccupancyMap3d map;
  LoopClosureDetector loop;
  KeySweeps key_sweeps;
  // Surfaces a standing robot's sweeps are checked against: the last run's objects, and those
  // the evidence sweeps kept since the robot last moved brought.
  std::vector<prefilter3d::PlaneRect> run_planes, evidence_planes;
  postfilter3d::SweepHistory3d history;
  postfilter3d::PostFilter3d postfilter;
  std::vector<postfilter3d::Classified3d> classified;
  bool have_classified = false;
  std::vector<Object3dInfo> live_objects;  // Pre-Filter objects merged over sweeps
  std::vector<CloudPoint3> last_cloud;
  std::int64_t last_index = 0, last_end_ns = 0;
  Eigen::Vector3d last_origin{0, 0, 0};
  std::uint64_t versions = 0;
  Map3dEncoded<std::string> last_binary;  // the newest encodings, carried by later snapshots
  Map3dEncoded<std::vector<Eigen::Vector3f>> last_occupied;
  std::size_t last_memory_bytes = 0;

  // --- counters ---
  std::atomic<std::uint64_t> scans_in{0}, no_buffer{0}, motor_readings{0}, motor_sessions{0},
      scans_without_angle{0}, forwarded{0}, mirrored_count{0}, pose_timeouts{0},
      pose_extrapolated{0}, sweeps_done{0}, sweeps_no_buffer{0}, postfilter_runs{0},
      loop_closures{0}, postfilter_objects{0}, history_bytes{0}, map_bytes{0}, binary_encodings{0},
      occupied_encodings{0};
  std::atomic<std::uint64_t> echoes{0}, out_of_range{0}, robot_body{0}, outliers{0}, surface{0},
      affected{0}, valid{0}, invalid{0}, objects{0};
  std::atomic<std::uint64_t> sc_scans{0}, sc_sweeps{0}, sc_no_angle{0}, sc_no_pose{0}, sc_over{0};
  std::atomic<std::size_t> pending_depth{0};
  std::atomic<std::uint64_t> known_mirror_echoes{0}, sweeps_not_kept{0}, stop_runs{0},
      evidence_sweeps{0};
  // Published by the map thread after each Post-Filter run, read by the sweep thread.
  std::atomic<std::shared_ptr<const postfilter3d::KnownMirrors3d>> known_mirrors;
  std::atomic<std::size_t> mu_surface{0}, mu_cleared{0}, mu_reflected{0}, mu_glass{0},
      mu_viewpoints{0};
  LatencyHistogram assembly_latency, prefilter_latency, insertion_latency, postfilter_latency,
      handoff_latency, publish_latency;
  std::atomic<std::int64_t> sweep_busy_since{0}, map_busy_since{0};

  std::thread sweep_thread, map_thread;
};

}  // namespace refmap::pipeline
