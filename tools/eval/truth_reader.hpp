// Reads refmap-sim's ground truth (docs/scene-format.md, "Truth file") into what the evaluation
// needs: the surfaces by category, and the true pose of every scan by its sensor stamp.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "tools/eval/map_metrics.hpp"

namespace refmap::eval {

struct TruthObject {
  int index = 0;
  std::string id, kind;  // kind: diffuse | mirror | glass | metal
  std::vector<Eigen::Vector2d> points;  // polyline, scene frame
  std::uint64_t direct_hits = 0;        // echoes labelled real/mirror/glass/metal surface
  std::uint64_t through_glass_hits = 0; // echoes labelled through_glass
};

struct TruthPose {
  double t = 0.0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double yaw = 0.0;
};

struct Truth {
  std::vector<TruthObject> objects;
  std::unordered_map<std::uint32_t, TruthPose> pose_by_stamp;  // raw 24-bit stamp -> pose
  std::size_t scans = 0;
};

// Throws std::runtime_error naming the file and the problem.
Truth read_truth(const std::string& path);

// The segments the map is scored against. Mirror and metal surfaces are "mirror" (specular
// reflectors), glass "glass"; a diffuse object seen only through glass is "behind_glass", one seen
// directly "walls". Objects no beam ever reached are left out of coverage (nothing can map them)
// but still count as real surfaces for the phantom test (include_unseen = true).
std::vector<TruthSegment> truth_segments(const Truth& truth, bool include_unseen);

}  // namespace refmap::eval
