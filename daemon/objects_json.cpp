#include "daemon/objects_json.hpp"

namespace refmap::daemon {
namespace {

namespace pf = pipeline::postfilter;

nlohmann::json point(const Eigen::Vector2f& p) { return nlohmann::json::array({p.x(), p.y()}); }

nlohmann::json seen(const pf::SeenAt& s) {
  return {{"sequence", s.sequence}, {"time", static_cast<double>(s.host_time_ns) * 1e-9}};
}

nlohmann::json object_json(const pf::ReflectiveObject& o) {
  const pf::Votes& v = o.votes;
  return {{"id", o.id},
          {"kind", pf::to_string(o.kind)},
          {"a", point(o.a)},
          {"b", point(o.b)},
          {"length_m", o.length_m},
          {"confidence", o.confidence},
          {"supporting_scans", o.supporting_scans},
          {"surface_points", o.surface_points},
          {"behind_points", o.behind_points},
          {"first_seen", seen(o.first_seen)},
          {"last_seen", seen(o.last_seen)},
          {"decided_in_run", o.decided_in_run},
          {"votes",
           {{"intensity_factor",
             {{"vote", pf::to_string(v.intensity_factor.vote)},
              {"value", v.intensity_factor.value},
              {"mean_behind", v.intensity_factor.mean_behind},
              {"mean_surface", v.intensity_factor.mean_surface},
              {"behind_points", v.intensity_factor.behind_points},
              {"surface_points", v.intensity_factor.surface_points}}},
            {"backprojection",
             {{"vote", pf::to_string(v.backprojection.vote)},
              {"translation_m", v.backprojection.translation_m},
              {"rotation_rad", v.backprojection.rotation_rad},
              {"fitness", v.backprojection.fitness},
              {"converged", v.backprojection.converged},
              {"points", v.backprojection.points}}},
            {"intensity_variation",
             {{"vote", pf::to_string(v.variation.vote)},
              {"value", v.variation.value},
              {"points", v.variation.points}}}}}};
}

}  // namespace

nlohmann::json objects_to_json(const pf::ObjectsSnapshot& snapshot, std::size_t max_points) {
  nlohmann::json objects = nlohmann::json::array();
  for (const pf::ReflectiveObject& o : snapshot.objects) objects.push_back(object_json(o));
  nlohmann::json points = nlohmann::json::array();
  const std::size_t n = snapshot.backprojected.size();
  const std::size_t step = max_points == 0 ? n + 1 : (n + max_points - 1) / std::max<std::size_t>(max_points, 1);
  for (std::size_t i = 0; max_points > 0 && i < n; i += std::max<std::size_t>(step, 1)) {
    points.push_back(point(snapshot.backprojected[i]));
  }
  return {{"version", snapshot.version},
          {"runs", snapshot.runs},
          {"trigger", snapshot.trigger},
          {"history", {{"scans", snapshot.history_scans}, {"bytes", snapshot.history_bytes}}},
          {"objects", objects},
          {"backprojected_points", points}};
}

}  // namespace refmap::daemon
