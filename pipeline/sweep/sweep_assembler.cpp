#include "pipeline/sweep/sweep_assembler.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace refmap::pipeline::sweep {

namespace {

std::string bad(const char* field, double value, const char* rule) {
  std::ostringstream s;
  s << field << " = " << value << ": " << rule;
  return s.str();
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

std::string RigExtrinsics::validate() const {
  if (!mount.allFinite() || mount.norm() > 5.0) return bad("rig.mount", mount.norm(), "must be finite and within 5 m of the robot origin");
  if (!optical_offset.allFinite() || optical_offset.norm() > 0.5)
    return bad("rig.optical_offset", optical_offset.norm(), "must be finite and at most 0.5 m");
  if (!(std::abs(tilt_rad) <= 0.5)) return bad("rig.tilt_rad", tilt_rad, "must be in [-0.5, 0.5]");
  if (!(std::abs(clock_offset_s) <= 1.0)) return bad("rig.clock_offset_s", clock_offset_s, "must be in [-1, 1]");
  return {};
}

std::string SweepOptions::validate() const {
  if (max_lines < 1 || max_lines > 4000) return bad("sweep.max_lines", max_lines, "must be in [1, 4000]");
  if (!(min_range_m >= 0.0 && min_range_m < max_range_m)) return bad("sweep.min_range_m", min_range_m, "must be in [0, max_range_m)");
  if (!(max_range_m > 0.0 && max_range_m <= 100.0)) return bad("sweep.max_range_m", max_range_m, "must be in (0, 100]");
  return {};
}

Eigen::Vector3d RigTransform::optical_centre(const slam::Pose2& robot, double rig_angle) const {
  return point(robot, rig_angle, 0.0, 0.0);
}

Eigen::Vector3d RigTransform::point(const slam::Pose2& robot, double rig_angle, double beam_angle,
                                    double range) const {
  const Eigen::Vector3d beam(range * std::cos(beam_angle), range * std::sin(beam_angle), 0.0);
  const Eigen::Vector3d in_rig = x_.optical_offset + Eigen::AngleAxisd(-x_.tilt_rad, Eigen::Vector3d::UnitY()) * beam;
  const Eigen::Vector3d in_robot = x_.mount + Eigen::AngleAxisd(rig_angle, Eigen::Vector3d::UnitX()) * in_rig;
  return Eigen::Vector3d(robot.x, robot.y, 0.0) + Eigen::AngleAxisd(robot.yaw, Eigen::Vector3d::UnitZ()) * in_robot;
}

SweepAssembler::SweepAssembler(const SweepOptions& options, const RigExtrinsics& extrinsics,
                               std::function<void(const Sweep&)> on_sweep, int beams)
    : options_(options),
      transform_(extrinsics),
      clock_offset_s_(extrinsics.clock_offset_s),
      on_sweep_(std::move(on_sweep)) {
  sweep_.beams = beams;
  sweep_.points.resize(static_cast<std::size_t>(options_.max_lines) * static_cast<std::size_t>(beams) *
                       kMaxEchoesPerBeam);
}

void SweepAssembler::clear_line(int line) {
  const std::size_t per_line = static_cast<std::size_t>(sweep_.beams) * kMaxEchoesPerBeam;
  const std::size_t first = static_cast<std::size_t>(line) * per_line;
  for (std::size_t i = 0; i < per_line; ++i) {
    SweepPoint& p = sweep_.points[first + i];
    p = SweepPoint{};
    p.x = p.y = p.z = kNaN;
    p.line = static_cast<std::uint16_t>(line);
    p.beam = static_cast<std::uint16_t>(i / kMaxEchoesPerBeam);
    p.echo = static_cast<std::uint8_t>(i % kMaxEchoesPerBeam);
  }
}

void SweepAssembler::start_sweep(std::int64_t index) {
  sweep_.index = index;
  sweep_.lines = 0;
  sweep_.valid_points = 0;
  has_first_ = false;
  in_sweep_ = true;
  line_open_ = false;
}

void SweepAssembler::emit() {
  if (!in_sweep_ || sweep_.lines == 0) return;
  sweep_.origin = 0.5 * (first_centre_ + last_centre_);
  ++counters_.sweeps;
  if (on_sweep_) on_sweep_(sweep_);
}

void SweepAssembler::flush() {
  emit();
  in_sweep_ = false;
}

SweepAssembler::Placed SweepAssembler::add(const LaserScan& scan, const RigAngleProvider& angles,
                                           const RobotPoseSource& poses) {
  auto beam_time = [&](int beam) {
    return scan.host_time_ns +
           static_cast<std::int64_t>(std::llround((beam * scan.beam_time_increment_s + clock_offset_s_) * 1e9));
  };
  if (scan.beam_count <= 0) return Placed::kAdded;
  if (!angles.covers(beam_time(scan.beam_count - 1))) return Placed::kWaitingForAngle;
  ++counters_.scans;
  line_open_ = false;
  bool over_capacity = false;
  for (int b = 0; b < scan.beam_count && b < sweep_.beams; ++b) {
    const std::int64_t t = beam_time(b);
    const std::optional<double> angle = angles.angle_at(t);
    if (!angle) {
      ++counters_.beams_without_angle;
      continue;
    }
    const std::optional<slam::Pose2> pose = poses.pose_at(t);
    if (!pose) {
      ++counters_.beams_without_pose;
      continue;
    }
    // The half turn this beam belongs to; a scan line that straddles a cut is split there.
    const auto index = static_cast<std::int64_t>(std::floor(*angle / std::numbers::pi));
    if (!in_sweep_) start_sweep(index);
    if (index != sweep_.index) {
      emit();
      start_sweep(index);
      over_capacity = false;
    }
    if (!line_open_) {
      if (sweep_.lines >= options_.max_lines) {
        if (!over_capacity) ++counters_.lines_over_capacity;
        over_capacity = true;
        continue;
      }
      clear_line(sweep_.lines);
      ++sweep_.lines;
      line_open_ = true;
    }
    const auto line = static_cast<std::size_t>(sweep_.lines - 1);
    const Eigen::Vector3d centre = transform_.optical_centre(*pose, *angle);
    if (!has_first_) {
      sweep_.start_ns = t;
      sweep_.start_angle = *angle;
      first_centre_ = centre;
      has_first_ = true;
    }
    sweep_.end_ns = t;
    sweep_.end_angle = *angle;
    last_centre_ = centre;
    const auto beam = static_cast<std::size_t>(b);
    const int echoes = std::min<int>(scan.echo_count[beam], kMaxEchoesPerBeam);
    for (int e = 0; e < echoes; ++e) {
      const EchoReturn& r = scan.echoes[beam][static_cast<std::size_t>(e)];
      if (r.range_m < options_.min_range_m || r.range_m > options_.max_range_m) continue;
      const Eigen::Vector3d p = transform_.point(*pose, *angle, scan.beam_angle(b), r.range_m);
      SweepPoint& slot =
          sweep_.points[(line * static_cast<std::size_t>(sweep_.beams) + beam) * kMaxEchoesPerBeam + static_cast<std::size_t>(e)];
      slot.x = static_cast<float>(p.x());
      slot.y = static_cast<float>(p.y());
      slot.z = static_cast<float>(p.z());
      slot.range = r.range_m;
      slot.intensity = r.intensity;
      slot.time_ns = t;
      ++sweep_.valid_points;
    }
  }
  return Placed::kAdded;
}

}  // namespace refmap::pipeline::sweep
