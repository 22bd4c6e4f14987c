#include "tools/eval/object_eval.hpp"

#include <algorithm>
#include <limits>

namespace refmap::eval {

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

namespace {

bool lies_on(const FoundObject& f, const TruthObject& t, double tolerance) {
  for (std::size_t i = 0; i + 1 < t.points.size(); ++i) {
    if (point_segment_distance(f.a, t.points[i], t.points[i + 1]) <= tolerance &&
        point_segment_distance(f.b, t.points[i], t.points[i + 1]) <= tolerance) {
      return true;
    }
  }
  return false;
}

double polyline_length(const std::vector<Eigen::Vector2d>& points) {
  double length = 0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) length += (points[i + 1] - points[i]).norm();
  return length;
}

nlohmann::json point_json(const Eigen::Vector2d& p) { return nlohmann::json::array({p.x(), p.y()}); }

}  // namespace

nlohmann::json evaluate_objects(const Truth& truth, const std::vector<FoundObject>& found,
                                const ObjectMatchOptions& options) {
  nlohmann::json entries = nlohmann::json::array();
  std::vector<bool> matched(found.size(), false);
  for (const TruthObject& t : truth.objects) {
    if (t.kind != "mirror" && t.kind != "glass") continue;
    const FoundObject* best = nullptr;
    for (std::size_t i = 0; i < found.size(); ++i) {
      if (!lies_on(found[i], t, options.max_endpoint_distance_m)) continue;
      matched[i] = true;
      if (!best || (found[i].b - found[i].a).norm() > (best->b - best->a).norm()) best = &found[i];
    }
    const double length = polyline_length(t.points);
    nlohmann::json e = {{"truth_id", t.id}, {"kind", t.kind}, {"length_m", length}};
    if (best) {
      const double found_length = (best->b - best->a).norm();
      e["found_kind"] = best->kind;
      e["found_id"] = best->id;
      e["found_length_m"] = found_length;
      e["length_err_m"] = std::abs(found_length - length);
    } else {
      e["found_kind"] = nullptr;
      e["found_id"] = nullptr;
      e["found_length_m"] = nullptr;
      e["length_err_m"] = nullptr;
    }
    entries.push_back(std::move(e));
  }
  // A found object on a real wall (or nowhere) is a false object.
  nlohmann::json false_objects = nlohmann::json::array();
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (matched[i]) continue;
    false_objects.push_back({{"id", found[i].id}, {"kind", found[i].kind}, {"a", point_json(found[i].a)},
                             {"b", point_json(found[i].b)}});
  }
  return {{"objects", entries}, {"false_objects", false_objects}};
}

std::optional<double> backprojection_error_median(const Truth& truth,
                                                  const std::vector<Eigen::Vector2d>& points) {
  if (points.empty()) return std::nullopt;
  std::vector<double> distances;
  distances.reserve(points.size());
  for (const Eigen::Vector2d& p : points) {
    double best = std::numeric_limits<double>::infinity();
    for (const TruthObject& t : truth.objects) {
      if (t.kind == "mirror" || t.kind == "glass") continue;
      for (std::size_t i = 0; i + 1 < t.points.size(); ++i) {
        best = std::min(best, point_segment_distance(p, t.points[i], t.points[i + 1]));
      }
    }
    distances.push_back(best);
  }
  const auto mid = distances.begin() + static_cast<std::ptrdiff_t>(distances.size() / 2);
  std::nth_element(distances.begin(), mid, distances.end());
  return *mid;
}

}  // namespace refmap::eval
