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
  // From the truth's `seen_parts` (docs/simulator.md, "Seen parts"): the stretches beams
  // reached, as arc lengths along `points`, sorted and disjoint. `seen`: directly, through
  // glass, or crossing this pane / bouncing off this mirror; `seen_mirrored`: only as a mirror
  // showed it (its true place; not in `seen`: docs/eval.md, "Coverage of what was seen").
  std::vector<ArcInterval> seen, seen_mirrored;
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
  bool has_seen_parts = false;  // false for truth files written before `seen_parts`
};

// Throws std::runtime_error naming the file and the problem.
Truth read_truth(const std::string& path);

// The segments the map is scored against. Mirror and metal surfaces are "mirror" (specular
// reflectors), glass "glass"; a diffuse object seen only through glass is "behind_glass", one seen
// directly "walls". Objects no beam ever reached are left out of coverage (nothing can map them)
// but still count as real surfaces for the phantom test (include_unseen = true). With seen parts
// in the truth, each segment carries its share of the object's `seen` stretches.
std::vector<TruthSegment> truth_segments(const Truth& truth, bool include_unseen);

// The sorted union of intervals (touching ones joined).
std::vector<ArcInterval> union_of(std::vector<ArcInterval> intervals);

}  // namespace refmap::eval
