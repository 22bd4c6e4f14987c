// Scoring of a 3D map and its reflective objects against a 3D scene's truth (issue 7): pure, no
// I/O beyond what the caller already loaded (tools/sim/world3d/scene3d.hpp). refmap-eval's 3D
// mode reads the run's files and calls score_map3d(); the 3D Post-Filter's tests call it on the
// map they built in-process.
//
// Distances are to the scene's real surfaces: every face of every object (mirror and glass
// surfaces included: a voxel on a mirror is real, one behind it is a phantom).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "tools/sim/world3d/scene3d.hpp"

namespace refmap::eval3d {

// An object the run found (objects.json's 3D corners, or the Post-Filter's Classified3d).
struct FoundObject3d {
  std::string kind;  // "mirror", "glass" or "unknown"
  std::array<Eigen::Vector3d, 4> corners;  // world, in order around the rectangle
  double width_m = 0.0, height_m = 0.0;    // as the run reported them
};

struct Map3dScoreOptions {
  double near_voxels = 2.0;    // "near a surface": within this many voxel edges
  double sample_step_m = 0.05; // surface sampling for coverage and behind-glass
  // A found object matches a truth mirror/pane when their normals are within this angle, the
  // found centre lies within match_plane_m of the truth plane, and the found rectangle's centre
  // lies inside the truth polygon grown by match_margin_m (in its plane).
  double match_angle_rad = 0.2618;  // 15 deg
  double match_plane_m = 0.10;
  double match_margin_m = 0.10;
};

struct TruthObjectScore3d {
  std::string id;          // the scene object's id
  std::string truth_kind;  // "mirror" or "glass"
  std::string found_kind = "none";  // of the best match (nearest centre), "none" if unmatched
  int found_index = -1;             // into the `found` span
  double width_m = 0.0, height_m = 0.0;              // truth (the longer side nearer the vertical is height)
  double found_width_m = 0.0, found_height_m = 0.0;  // the match's
  double width_error_m = 0.0, height_error_m = 0.0;  // found - truth
  // Per truth corner, the distance to the nearest found corner (m), and their maximum.
  std::array<double, 4> corner_errors_m{};
  double max_corner_error_m = 0.0;
  double coverage = 0.0;  // mirrors and panes: share of the surface area with an occupied voxel near
};

struct Map3dScore {
  std::size_t occupied_voxels = 0;
  std::size_t phantom_voxels = 0;   // farther than near_voxels from every real surface
  double phantom_fraction = 0.0;    // phantom / occupied (0 for an empty map)
  std::vector<TruthObjectScore3d> objects;  // mirrors and panes of the scene, in scene order
  int false_objects = 0;            // found objects matching no truth mirror or pane
  std::size_t behind_glass_samples = 0;  // sampled real surface points seen through a pane
  double behind_glass_kept = 0.0;   // share of them with an occupied voxel near (1 if none)
  double mirror_coverage = 0.0;     // share of all mirrors' area with an occupied voxel near
};

// Optical centres from which the scene was swept: the rig's axis point on the truth trajectory
// at the middle of every half turn (the scene's rpm), over the whole trajectory.
std::vector<Eigen::Vector3d> sweep_origins(const sim3d::Scene3d& scene);

// `occupied`: the map's occupied voxel centres; `resolution_m` its voxel edge; `origins` the
// sweep origins behind-glass visibility is judged from (sweep_origins(scene) if unknown).
Map3dScore score_map3d(const sim3d::Scene3d& scene, std::span<const Eigen::Vector3f> occupied,
                       double resolution_m, std::span<const FoundObject3d> found,
                       std::span<const Eigen::Vector3d> origins, const Map3dScoreOptions& options = {});

nlohmann::json to_json(const Map3dScore& score);

}  // namespace refmap::eval3d
