#include "tools/eval/scene_eval.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <fstream>
#include <stdexcept>

#include "tools/eval/alignment.hpp"
#include "tools/eval/object_eval.hpp"
#include "tools/eval/map_metrics.hpp"

namespace refmap::eval {
namespace {

nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// Per found object: found_length_m - truth_span_m of the evaluate_objects entry it is the
// found_id of (signed: too long is positive), or nothing when it lies on no truth object.
std::vector<std::optional<double>> found_length_errors(const std::vector<FoundObject>& found,
                                                       const nlohmann::json& entries) {
  std::vector<std::optional<double>> errors(found.size());
  for (std::size_t i = 0; i < found.size(); ++i) {
    for (const auto& e : entries) {
      if (!e["found_id"].is_string() || e["found_id"].get<std::string>() != found[i].id) continue;
      errors[i] = e["found_length_m"].get<double>() - e["truth_span_m"].get<double>();
      break;
    }
  }
  return errors;
}

}  // namespace

nlohmann::json evaluate_run(const Truth& truth, const std::string& run_dir,
                            const RunEvalOptions& options, RunArtifacts* artifacts) {
  const std::filesystem::path dir(run_dir);
  std::ifstream in(dir / "trajectory.json");
  if (!in) throw std::runtime_error((dir / "trajectory.json").string() + ": cannot open");
  const nlohmann::json trajectory = nlohmann::json::parse(in, nullptr, false);
  if (trajectory.is_discarded() || !trajectory.contains("poses")) {
    throw std::runtime_error((dir / "trajectory.json").string() + ": not a refmapd trajectory");
  }
  std::vector<Eigen::Vector2d> estimated, reference;
  for (const auto& p : trajectory.at("poses")) {
    const auto stamp = static_cast<std::uint32_t>(p.at("sensor_time_ms").get<std::uint64_t>() & 0xffffffu);
    const auto it = truth.pose_by_stamp.find(stamp);
    if (it == truth.pose_by_stamp.end()) continue;
    estimated.emplace_back(p.at("x").get<double>(), p.at("y").get<double>());
    reference.push_back(it->second.position);
  }
  if (estimated.size() < 2) {
    throw std::runtime_error(run_dir + ": fewer than 2 poses match the truth by sensor stamp");
  }
  const Rigid2 scene_from_map = align_rigid(estimated, reference);
  const TrajectoryError ate = absolute_trajectory_error(estimated, reference, scene_from_map);

  const OccupancyMap map = read_occupancy_map((dir / "map.yaml").string());
  // Phantoms against every surface; coverage only of surfaces some beam reached.
  const auto all = truth_segments(truth, true);
  const auto seen = truth_segments(truth, false);
  const MapScores phantoms = score_map(map, scene_from_map, all);
  const MapScores coverage = score_map(map, scene_from_map, seen);

  // objects.json (issue 6): the found objects and back-projected points, in the map frame.
  std::vector<FoundObject> found;
  std::vector<Eigen::Vector2d> backprojected;
  if (std::ifstream objects_in(dir / "objects.json"); objects_in) {
    const nlohmann::json objects = nlohmann::json::parse(objects_in, nullptr, false);
    if (objects.is_discarded()) throw std::runtime_error((dir / "objects.json").string() + ": not JSON");
    const auto point = [&](const nlohmann::json& j) {
      return scene_from_map.apply(Eigen::Vector2d(j.at(0).get<double>(), j.at(1).get<double>()));
    };
    for (const auto& o : objects.value("objects", nlohmann::json::array())) {
      found.push_back({o.at("id").dump(), o.at("kind").get<std::string>(), point(o.at("a")), point(o.at("b"))});
    }
    for (const auto& p : objects.value("backprojected_points", nlohmann::json::array())) {
      backprojected.push_back(point(p));
    }
  }
  // Coverage of each seen truth object (its segments summed by length): where a category's
  // figure comes from.
  struct ObjectCoverage {
    double covered = 0.0, length = 0.0;
    double seen_covered = 0.0, seen_length = 0.0;
    SurfaceCategory category = SurfaceCategory::Wall;
  };
  std::map<int, ObjectCoverage> by_object;  // truth index
  for (std::size_t i = 0; i < seen.size() && i < coverage.per_object.size(); ++i) {
    const double length = (seen[i].b - seen[i].a).norm();
    ObjectCoverage& c = by_object[seen[i].id];
    c.covered += coverage.per_object[i].second * length;
    c.length += length;
    c.seen_covered += coverage.per_segment_seen[i].covered_length;
    c.seen_length += coverage.per_segment_seen[i].seen_length;
    c.category = seen[i].category;
  }
  constexpr std::array<const char*, 4> kCategory{"mirror", "glass", "behind_glass", "walls"};
  nlohmann::json coverage_objects = nlohmann::json::array();
  for (const auto& [index, c] : by_object) {
    nlohmann::json entry = {{"truth_id", truth.objects[static_cast<std::size_t>(index)].id},
                            {"category", kCategory[static_cast<std::size_t>(c.category)]},
                            {"length_m", c.length},
                            {"coverage", c.length > 0 ? c.covered / c.length : 0.0}};
    if (truth.has_seen_parts) {
      entry["seen_length_m"] = c.seen_length;
      entry["coverage_seen"] = c.seen_length > 0 ? nlohmann::json(c.seen_covered / c.seen_length) : nlohmann::json(nullptr);
    }
    coverage_objects.push_back(std::move(entry));
  }
  const nlohmann::json object_scores = evaluate_objects(truth, found);
  const auto backprojection = backprojection_error_median(truth, backprojected);

  nlohmann::json result = {{"ate_rmse_m", ate.rmse_m},
          {"ate_max_m", ate.max_m},
          {"poses_matched", ate.pairs},
          {"alignment", {{"yaw", scene_from_map.yaw}, {"x", scene_from_map.t.x()}, {"y", scene_from_map.t.y()}}},
          {"phantom_fraction", phantoms.phantom_fraction},
          {"occupied_cells", phantoms.occupied_cells},
          {"phantom_cells", phantoms.phantom_cells},
          {"coverage",
           {{"mirror", optional_json(coverage.mirror)},
            {"glass", optional_json(coverage.glass)},
            {"behind_glass", optional_json(coverage.behind_glass)},
            {"walls", optional_json(coverage.walls)}}},
          {"coverage_objects", coverage_objects},
          {"objects", object_scores.at("objects")},
          {"false_objects", object_scores.at("false_objects")},
          {"backprojection_err_median_m", optional_json(backprojection)}};
  result["coverage_seen"] = {{"mirror", optional_json(coverage.seen.mirror)},
                             {"glass", optional_json(coverage.seen.glass)},
                             {"behind_glass", optional_json(coverage.seen.behind_glass)},
                             {"walls", optional_json(coverage.seen.walls)}};
  if (artifacts != nullptr) {
    artifacts->scene_from_map = scene_from_map;
    artifacts->surfaces = all;
    artifacts->unmapped = coverage.unmapped_seen;
    artifacts->found = found;
    artifacts->found_length_err_m = found_length_errors(found, object_scores.at("objects"));
    artifacts->estimated.clear();
    for (const Eigen::Vector2d& p : estimated) artifacts->estimated.push_back(scene_from_map.apply(p));
    artifacts->reference = reference;
    artifacts->map = map;
  }
  if (options.list_unmapped_seen) {
    // Longest first: where a map loses most of what the scanner saw.
    std::vector<UnmappedPart> parts = coverage.unmapped_seen;
    std::stable_sort(parts.begin(), parts.end(), [](const UnmappedPart& l, const UnmappedPart& r) {
      return (l.b - l.a).squaredNorm() > (r.b - r.a).squaredNorm();
    });
    nlohmann::json unmapped = nlohmann::json::array();
    for (const UnmappedPart& p : parts) {
      unmapped.push_back({{"truth_id", truth.objects[static_cast<std::size_t>(p.id)].id},
                          {"category", kCategory[static_cast<std::size_t>(p.category)]},
                          {"a", {p.a.x(), p.a.y()}},
                          {"b", {p.b.x(), p.b.y()}},
                          {"length_m", (p.b - p.a).norm()}});
    }
    result["unmapped_seen"] = std::move(unmapped);
  }
  return result;
}

}  // namespace refmap::eval
