// refmap-eval's `objects`: the reflective objects a run found (objects.json, docs/api.md) against
// the scene's mirror and glass objects (issue 6).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/eval/segment_distance.hpp"  // point_segment_distance
#include "tools/eval/truth_reader.hpp"

namespace refmap::eval {

struct FoundObject {
  std::string id;
  std::string kind;  // mirror | glass | unknown
  Eigen::Vector2d a{0, 0}, b{0, 0};  // scene frame
};

struct ObjectMatchOptions {
  // A found object lies on a truth object when both its end points are within this distance
  // of the truth segment's line (about four cells; the thesis' RANSAC threshold is 4 cm) and it
  // covers at least half of the segment (or the segment half of it).
  double max_endpoint_distance_m = 0.15;
};

// One entry per truth mirror or glass object: {truth_id, kind, found_kind (null if none),
// found_id, length_m, found_length_m, truth_span_m, length_err_m}. When several found objects
// lie on one truth object, the longest counts; its length is compared with the span of every
// truth object of the kind it lies on (a facade of panes found as one object). Also `false_objects`: found objects on no truth object, as
// [{id, kind, a, b}].
nlohmann::json evaluate_objects(const Truth& truth, const std::vector<FoundObject>& found,
                                const ObjectMatchOptions& options = {});

// Median distance of back-projected points (scene frame) to the nearest real (diffuse or metal)
// surface: where a mirrored point truly lies is on such a surface, so this is the error across
// the surface (the error along it is not seen). nullopt for no points.
std::optional<double> backprojection_error_median(const Truth& truth,
                                                  const std::vector<Eigen::Vector2d>& points);

}  // namespace refmap::eval
