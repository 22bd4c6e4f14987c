// refmap-eval's 3D mode (issue 7): a refmapd run's 3D map and objects against refmap-sim's 3D
// ground truth (docs/eval.md, "3D"). The reading lives here; the scoring is
// tools/eval/map3d_score.hpp.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/eval/map3d_score.hpp"
#include "tools/sim/world3d/scene3d.hpp"

namespace refmap::eval {

// True when the file's first line is a refmap-sim3d-truth header (docs/simulator-3d.md).
bool is_truth3d_file(const std::filesystem::path& file);

// The scene as the truth file records it: its objects' polygons and material kinds and the rig
// from the header, the trajectory from the scans' poses. Enough to score against without the
// scene file. Throws std::runtime_error naming the file and line on a malformed file.
sim3d::Scene3d read_truth3d(const std::filesystem::path& file);

// The 3D objects of a run's objects.json (refmapd writes "objects3d", daemon/http/api_json.cpp):
// the entries of its "objects3d" array, or else those of "objects" that carry 3D corners:
// {"kind": "mirror" | "glass" | ..., "corners": [[x, y, z] x 4], "width_m", "height_m"} (sizes
// from the corners when absent). Entries that are not such an
// object are skipped and counted in *skipped.
std::vector<eval3d::FoundObject3d> objects3d_from_json(const nlohmann::json& objects_json,
                                                       std::size_t* skipped = nullptr);

// Scores DIR/map3d.bt and DIR/objects.json (absent: no objects) against the scene:
// map3d_score's JSON plus, per object, the short keys truth_id, kind, width_err_m, height_err_m,
// and map_resolution_m, found_objects, skipped_objects. Throws std::runtime_error when the map
// is missing or not an OctoMap binary file.
// `scene_from_map` (x, y, yaw): where the run's map frame lies in the scene (refmapd's map frame
// is the robot's pose at its first 2D scan); absent: the map is in the scene's frame.
struct Frame2d {
  double x = 0.0, y = 0.0, yaw = 0.0;
};
nlohmann::json evaluate_run3d(const sim3d::Scene3d& scene, const std::filesystem::path& run_dir,
                              const std::optional<Frame2d>& scene_from_map = std::nullopt);

// The run's map frame in the scene: the truth pose of the scan that gave DIR/trajectory.json's
// first pose (matched by sensor stamp), composed with that pose's inverse. nullopt when the run
// has no trajectory.json; throws std::runtime_error when no pose matches a truth scan.
std::optional<Frame2d> scene_from_run_frame(const std::filesystem::path& truth_file,
                                            const std::filesystem::path& run_dir);

}  // namespace refmap::eval
