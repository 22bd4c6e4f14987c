// The trajectory in the TUM RGB-D benchmark's text format, which evo and the TUM tools read:
// one line "timestamp tx ty tz qx qy qz qw" per pose (seconds, metres, unit quaternion of the
// sensor's orientation in the map frame). Pure.
#pragma once

#include <span>
#include <string>

#include "pipeline/trajectory_log.hpp"

namespace refmap::pipeline {

// One line, '\n'-terminated. The timestamp is the host time of the scan (the same clock as
// trajectory.json's "time"), printed exactly from its nanoseconds; the pose lies in the plane
// (tz = 0) and turns about z only (qx = qy = 0, qz = sin(yaw/2), qw = cos(yaw/2)).
std::string tum_line(const TrajectoryEntry& entry);

// Every entry, in order (accepted or not, as in trajectory.json).
std::string to_tum(std::span<const TrajectoryEntry> entries);

}  // namespace refmap::pipeline
