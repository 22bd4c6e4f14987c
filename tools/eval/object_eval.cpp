#include "tools/eval/object_eval.hpp"

#include <algorithm>
#include <limits>
#include <string_view>

namespace refmap::eval {

namespace {

// How much of truth segment a-b the found object covers (m along it), when the found
// object's ends lie within `tolerance` of the segment's line; 0 otherwise.
double overlap(const FoundObject& f, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double tolerance) {
  const Eigen::Vector2d d = b - a;
  const double length = d.norm();
  if (length <= 0) return 0;
  const Eigen::Vector2d u = d / length;
  const Eigen::Vector2d n(-u.y(), u.x());
  if (std::abs((f.a - a).dot(n)) > tolerance || std::abs((f.b - a).dot(n)) > tolerance) return 0;
  const double s0 = (f.a - a).dot(u), s1 = (f.b - a).dot(u);
  return std::max(0.0, std::min(length, std::max(s0, s1)) - std::max(0.0, std::min(s0, s1)));
}

// A found object is on a truth object when it covers at least half of one of its segments
// (or half of itself, for a found piece shorter than that): one pane of a facade, or a mirror
// seen only in part, count; a collinear neighbour does not.
bool lies_on(const FoundObject& f, const TruthObject& t, double tolerance) {
  const double found_length = (f.b - f.a).norm();
  for (std::size_t i = 0; i + 1 < t.points.size(); ++i) {
    const double segment = (t.points[i + 1] - t.points[i]).norm();
    if (overlap(f, t.points[i], t.points[i + 1], tolerance) >= 0.5 * std::min(segment, found_length)) return true;
  }
  return false;
}

double polyline_length(const std::vector<Eigen::Vector2d>& points) {
  double length = 0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) length += (points[i + 1] - points[i]).norm();
  return length;
}

nlohmann::json point_json(const Eigen::Vector2d& p) { return nlohmann::json::array({p.x(), p.y()}); }

// The kind a truth object should be classified as, or empty when it is not a reflector to find.
// Shiny metal (the drive-by's aluminium) reflects specularly like a mirror: the laser draws the
// same phantom behind it, so it must be found and treated as a mirror (thesis 7.1: "the results
// for aluminium and the mirror are alike").
std::string_view expected_kind(std::string_view truth_kind) {
  if (truth_kind == "mirror" || truth_kind == "glass") return truth_kind;
  if (truth_kind == "metal") return "mirror";
  return {};
}

}  // namespace

nlohmann::json evaluate_objects(const Truth& truth, const std::vector<FoundObject>& found,
                                const ObjectMatchOptions& options) {
  nlohmann::json entries = nlohmann::json::array();
  std::vector<bool> matched(found.size(), false);
  for (const TruthObject& t : truth.objects) {
    const std::string_view expected = expected_kind(t.kind);
    if (expected.empty()) continue;
    const FoundObject* best = nullptr;
    for (std::size_t i = 0; i < found.size(); ++i) {
      if (!lies_on(found[i], t, options.max_endpoint_distance_m)) continue;
      matched[i] = true;
      if (!best || (found[i].b - found[i].a).norm() > (best->b - best->a).norm()) best = &found[i];
    }
    const double length = polyline_length(t.points);
    nlohmann::json e = {{"truth_id", t.id},
                        {"kind", t.kind},
                        {"expected_kind", expected},
                        {"length_m", length}};
    if (best) {
      const double found_length = (best->b - best->a).norm();
      // One found object over several truth objects of the kind in a row (the panes of a
      // facade between thin mullions) is measured against their span.
      // Along the truth object's own line, so a single truth segment spans its length.
      const Eigen::Vector2d u = (t.points.back() - t.points.front()).normalized();
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const TruthObject& other : truth.objects) {
        if (other.kind != t.kind || !lies_on(*best, other, options.max_endpoint_distance_m)) continue;
        for (const Eigen::Vector2d& q : other.points) {
          lo = std::min(lo, (q - t.points.front()).dot(u));
          hi = std::max(hi, (q - t.points.front()).dot(u));
        }
      }
      e["found_kind"] = best->kind;
      e["correct"] = best->kind == expected;
      e["found_id"] = best->id;
      e["found_length_m"] = found_length;
      e["truth_span_m"] = hi - lo;
      e["length_err_m"] = std::abs(found_length - (hi - lo));
    } else {
      e["found_kind"] = nullptr;
      e["correct"] = false;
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
