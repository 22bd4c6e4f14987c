// Sweep assembly (issue 7): the spun scanner's 2D scans become 3D sweeps. Each beam is placed
// with its own rig angle (interpolated from the motor's readings at the beam's time) and its own
// robot pose (the 2D SLAM pose at that time: motion during a 3 s half turn is compensated), and
// sweeps are cut where the unwrapped rig angle crosses a multiple of pi (half a turn covers all
// but a cone behind the scanner), not on time.
//
// Frames (the rig of docs/simulator-3d.md, "Rig geometry"): world <- robot (x, y, yaw of the 2D
// pose) <- rig (the axis point `mount`, rotation about robot +x by the rig angle) <- scanner
// (`optical_offset` from the axis point, scan plane pitched by `tilt` about the scanner's y) <-
// beam (range along (cos a, sin a, 0)).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/laser_scan.hpp"
#include "pipeline/sweep/rig_angle_track.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline::sweep {

// Extrinsic calibration of the rig (configuration: rig.*).
struct RigExtrinsics {
  Eigen::Vector3d mount{0.0, 0.0, 0.5};           // a point of the axis, robot frame (m)
  Eigen::Vector3d optical_offset{0.0, 0.0, 0.0};  // optical centre from that point, rotating frame (m)
  double tilt_rad = 0.0;                          // scan plane pitch about the scanner's y axis
  double clock_offset_s = 0.0;                    // added to scan times to get motor (host) times

  std::string validate() const;  // empty when valid, else "rig.<field> = <value>: ..."
};

// Beam -> world point, for one robot pose and rig angle.
class RigTransform {
 public:
  explicit RigTransform(const RigExtrinsics& extrinsics) : x_(extrinsics) {}
  Eigen::Vector3d optical_centre(const slam::Pose2& robot, double rig_angle) const;
  Eigen::Vector3d point(const slam::Pose2& robot, double rig_angle, double beam_angle, double range) const;

 private:
  RigExtrinsics x_;
};

// Where the robot was at a host time (the 2D SLAM trajectory, interpolated).
class RobotPoseSource {
 public:
  virtual ~RobotPoseSource() = default;
  virtual std::optional<slam::Pose2> pose_at(std::int64_t host_time_ns) const = 0;
};

// A robot that stands still (the thesis' standing scans, and tests).
class FixedPose final : public RobotPoseSource {
 public:
  explicit FixedPose(const slam::Pose2& pose) : pose_(pose) {}
  std::optional<slam::Pose2> pose_at(std::int64_t) const override { return pose_; }

 private:
  slam::Pose2 pose_;
};

struct SweepPoint {
  float x = 0.0f, y = 0.0f, z = 0.0f;  // world (m); NaN where the beam had no such echo
  float range = 0.0f;                  // m; 0: no echo
  float intensity = 0.0f;
  std::uint8_t echo = 0;               // 0-based echo index
  std::uint16_t line = 0;              // scan line within the sweep
  std::uint16_t beam = 0;
  std::int64_t time_ns = 0;            // host time of the beam
};

// An organised cloud: `lines` x `beams` x kMaxEchoesPerBeam slots, line-major; empty slots have
// range 0 and NaN coordinates (PCL's convention for organised clouds).
struct Sweep {
  std::int64_t index = 0;         // floor(angle / pi) of its half turn
  std::int64_t start_ns = 0, end_ns = 0;
  double start_angle = 0.0, end_angle = 0.0;  // rad, of the first and last placed beam
  Eigen::Vector3d origin{0.0, 0.0, 0.0};     // optical centre at the sweep's middle beam time
  int lines = 0;
  int beams = 0;
  std::size_t valid_points = 0;
  std::vector<SweepPoint> points;  // capacity fixed at construction

  const SweepPoint& at(int line, int beam, int echo) const {
    return points[(static_cast<std::size_t>(line) * static_cast<std::size_t>(beams) + static_cast<std::size_t>(beam)) *
                      kMaxEchoesPerBeam +
                  static_cast<std::size_t>(echo)];
  }
};

struct SweepOptions {
  int max_lines = 160;        // lines per sweep kept at most (10 rpm at 40 Hz: 120; raise for slower)
  double min_range_m = 0.1;   // shorter echoes are not placed (data sheet: 0.1 m)
  double max_range_m = 30.0;  // longer ones neither (appendix A: 30 m)

  std::string validate() const;
};

struct SweepCounters {
  std::uint64_t scans = 0;
  std::uint64_t sweeps = 0;
  std::uint64_t beams_without_angle = 0;  // inside a gap of the motor readings
  std::uint64_t beams_without_pose = 0;
  std::uint64_t lines_over_capacity = 0;  // scans beyond max_lines in one sweep (rig stalled?)
};

class SweepAssembler {
 public:
  enum class Placed : std::uint8_t {
    kAdded,             // placed (some beams may have lacked an angle or a pose: counted)
    kWaitingForAngle,   // the motor readings do not reach the scan's last beam yet: retry
  };

  // `on_sweep` is called from add() with each completed sweep; the reference is valid during the
  // call only (the buffer is reused).
  SweepAssembler(const SweepOptions& options, const RigExtrinsics& extrinsics,
                 std::function<void(const Sweep&)> on_sweep, int beams = kMaxBeams);

  Placed add(const LaserScan& scan, const RigAngleProvider& angles, const RobotPoseSource& poses);
  // Emits the sweep in progress, if it has any line (end of stream).
  void flush();

  const SweepCounters& counters() const { return counters_; }

 private:
  void start_sweep(std::int64_t index);
  void emit();
  void clear_line(int line);

  SweepOptions options_;
  RigTransform transform_;
  double clock_offset_s_;
  std::function<void(const Sweep&)> on_sweep_;
  Sweep sweep_;
  bool in_sweep_ = false;
  bool line_open_ = false;  // the current scan already has a line in the sweep
  bool has_first_ = false;  // the sweep has a placed beam
  Eigen::Vector3d first_centre_{0.0, 0.0, 0.0}, last_centre_{0.0, 0.0, 0.0};
  SweepCounters counters_;
};

}  // namespace refmap::pipeline::sweep
