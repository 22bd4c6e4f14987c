// The Loop-Closure trigger of the Post-Filter (thesis section 6.1.4, Figure 6.10; appendix A.4):
// the robot is back within thres_x, thres_y, thres_z = 0.5 m (per axis) of a pose at least
// checkAfterPoses = 500 poses older. The orientation is not considered (as in the thesis).
//
// Beyond the thesis' rule, which fires on every pose while the robot stays near its old path:
//  - an old pose counts only once the robot has left its neighbourhood (farther than the
//    radius on some axis): standing still is no return;
//  - one trigger per return: after a trigger the detector is disarmed; it re-arms once the
//    robot is farther than rearm_distance_m from where it triggered and no longer near any old
//    pose (the return is over);
//  - a robot that drives the same loop again never leaves its old path, so while disarmed a
//    new trigger also fires when it comes back within the radius of where the return began
//    (the anchor), at least min_pose_gap poses after the last trigger and having been farther
//    than rearm_distance_m from there: one trigger per lap.
//
// Efficient: poses are thinned to key positions at least keyframe_spacing_m apart (so a robot
// that stands still adds nothing) and kept in a spatial hash of radius-sized cells; a query
// looks at the 2 or 3 cells per axis the radius box overlaps. The hash and the key positions are
// reserved up front, so add() allocates only when the reserve is outgrown (amortised).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "slam/pose2.hpp"

namespace refmap::pipeline {

struct LoopClosureOptions {
  double radius_m = 0.5;             // thres_x = thres_y = thres_z (appendix A.4), > 0
  std::uint32_t min_pose_gap = 500;  // checkAfterPoses (appendix A.4), >= 1
  // Distance (per axis, m) the robot must get from where it triggered before it can trigger
  // again; >= radius_m.
  double rearm_distance_m = 1.0;
  // Poses closer than this to the last key position are not stored (m, > 0, <= radius_m / 2):
  // the match is then exact to within this distance.
  double keyframe_spacing_m = 0.05;
  std::size_t reserve_keyframes = 1 << 16;  // about 3 km of path at 0.05 m

  // Empty when valid, else the reason.
  std::string validate() const;
};

struct LoopClosureEvent {
  std::uint64_t pose_index = 0;     // the current pose, counted from 0
  std::uint64_t matched_index = 0;  // the old pose returned to
  Eigen::Vector3d position{0, 0, 0};
  Eigen::Vector3d matched_position{0, 0, 0};
  bool repeat_lap = false;  // fired by the lap rule (same place again) rather than a new return
};

class LoopClosureDetector {
 public:
  // Options must validate() (checked: invalid options are replaced by the defaults).
  explicit LoopClosureDetector(const LoopClosureOptions& options = {});

  // One pose per processed scan, in order; the event when this pose closes a loop.
  std::optional<LoopClosureEvent> add(const Eigen::Vector3d& position);
  std::optional<LoopClosureEvent> add(const slam::Pose2& pose) {
    return add(Eigen::Vector3d(pose.x, pose.y, 0.0));
  }

  void reset();  // forget the history (a new map)

  std::uint64_t poses() const { return poses_; }
  std::uint64_t triggers() const { return triggers_; }
  std::size_t keyframes() const { return keys_.size(); }
  const LoopClosureOptions& options() const { return options_; }

 private:
  struct Key {
    Eigen::Vector3d position;
    std::uint64_t pose_index;  // first pose at this key position
    std::int32_t next;         // next key in the same hash cell, -1: none
    bool left = false;         // the robot has been farther than the radius from it since
  };
  struct Slot {
    std::int64_t cell = kEmpty;
    std::int32_t head = -1;
  };
  static constexpr std::int64_t kEmpty = std::numeric_limits<std::int64_t>::min();

  std::int64_t cell_key(const Eigen::Vector3d& p) const;
  std::int64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) const;
  Slot* find_slot(std::int64_t cell);
  const Slot* find_slot(std::int64_t cell) const;
  void insert_key(const Eigen::Vector3d& p);
  void grow_table();
  // The nearest key within the radius box that is old enough and was left; -1 if none.
  std::int32_t match(const Eigen::Vector3d& p) const;

  LoopClosureOptions options_;
  double inv_cell_;
  std::vector<Key> keys_;
  std::vector<Slot> table_;  // open addressing, size a power of two, at most half full
  std::size_t used_slots_ = 0;
  std::vector<std::int32_t> pending_;  // keys the robot has not yet left
  std::uint64_t poses_ = 0;
  std::uint64_t triggers_ = 0;

  bool armed_ = true;
  bool left_trigger_ = false;
  Eigen::Vector3d trigger_position_{0, 0, 0};
  std::uint64_t trigger_index_ = 0;
};

}  // namespace refmap::pipeline
