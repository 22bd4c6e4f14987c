#include "daemon/http/api_json.hpp"

#include <cmath>

#include "version/build_info.hpp"

namespace refmap::daemon::http {

nlohmann::json build_json() {
  const build::BuildInfo& b = build::info();
  return {{"commit", b.commit}, {"build_type", b.build_type}, {"compiler", b.compiler}};
}

std::string build_version() { return std::string(build::info().version); }

namespace {

double mm(float metres) { return std::round(static_cast<double>(metres) * 1000.0) / 1000.0; }

void add_points(nlohmann::json& out, std::span<const pipeline::ScanPoint> points) {
  for (const auto& p : points) {
    out.push_back({mm(p.x_m), mm(p.y_m), std::round(static_cast<double>(p.intensity)),
                   pipeline::to_string(p.label)});
  }
}

}  // namespace

std::string dump(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string error_body(std::string_view code, std::string_view reason) {
  return dump({{"error", code}, {"reason", reason}});
}

nlohmann::json pose_json(const pipeline::TrajectoryEntry& e) {
  return {{"sequence", e.sequence},
          {"time", static_cast<double>(e.host_time_ns) / 1e9},
          {"x", e.pose.x},
          {"y", e.pose.y},
          {"yaw", e.pose.yaw},
          {"accepted", e.accepted}};
}

nlohmann::json trajectory_json(const pipeline::TrajectoryLog& log, std::size_t since) {
  const std::size_t n = log.size();
  nlohmann::json poses = nlohmann::json::array();
  for (std::size_t i = since; i < n; ++i) poses.push_back(pose_json(log.at(i)));
  return {{"poses", std::move(poses)}, {"next", n}};
}

nlohmann::json scan_json(const LiveScanFrame& frame) {
  const pipeline::MaskedScan& s = frame.scan;
  nlohmann::json points = nlohmann::json::array();
  add_points(points, s.mapping_points());
  add_points(points, s.affected_points());
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : s.object_view()) {
    objects.push_back({{"a", {mm(o.first.x()), mm(o.first.y())}},
                       {"b", {mm(o.last.x()), mm(o.last.y())}}});
  }
  return {{"sequence", s.sequence},
          {"time", static_cast<double>(s.host_time_ns) / 1e9},
          {"sensor_time_ms", s.sensor_time_ms},
          {"pose", {{"x", frame.pose.x}, {"y", frame.pose.y}, {"yaw", frame.pose.yaw}}},
          {"accepted", frame.accepted},
          {"angle_min", static_cast<double>(s.angle_min_rad)},
          {"angle_increment", static_cast<double>(s.angle_increment_rad)},
          {"beam_count", s.beam_count},
          {"points", std::move(points)},
          {"objects", std::move(objects)}};
}

nlohmann::json object3d_json(const pipeline::Object3dInfo& o) {
  nlohmann::json corners = nlohmann::json::array();
  for (const Eigen::Vector3f& c : o.corners) corners.push_back({mm(c.x()), mm(c.y()), mm(c.z())});
  const auto vote = [](const pipeline::Object3dInfo::VoteValue& v) {
    return nlohmann::json{{"vote", v.vote}, {"value", v.value}};
  };
  return {{"id", o.id},
          {"kind", o.kind},
          {"confidence", o.confidence},
          {"corners", std::move(corners)},
          {"normal", {o.normal.x(), o.normal.y(), o.normal.z()}},
          {"width_m", mm(o.width_m)},
          {"height_m", mm(o.height_m)},
          {"votes",
           {{"intensity_factor", vote(o.intensity_factor)},
            {"backprojection", vote(o.backprojection)},
            {"variation", vote(o.variation)}}},
          {"sweeps_seen", o.sweeps_seen},
          {"last_sweep", o.last_sweep}};
}

nlohmann::json objects3d_json(const std::vector<pipeline::Object3dInfo>& objects) {
  nlohmann::json out = nlohmann::json::array();
  for (const pipeline::Object3dInfo& o : objects) out.push_back(object3d_json(o));
  return out;
}

nlohmann::json map3d_frame_json(const pipeline::Map3dSnapshot& s, bool with_objects) {
  nlohmann::json j = {{"type", "map3d"},
                      {"version", s.version},
                      {"sweeps", s.sweeps},
                      {"sweep_index", s.sweep_index},
                      {"sweep_origin", {s.sweep_origin.x(), s.sweep_origin.y(), s.sweep_origin.z()}},
                      {"occupied_voxels", s.occupied_voxels()},
                      {"occupied_version", s.occupied.version},
                      {"cloud_points", s.cloud.size()},
                      {"resolution", s.resolution_m},
                      {"postfilter_runs", s.postfilter_runs}};
  if (with_objects) j["objects"] = objects3d_json(s.objects);
  return j;
}

bool same_objects3d(const std::vector<pipeline::Object3dInfo>& a, const std::vector<pipeline::Object3dInfo>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].id != b[i].id || a[i].kind != b[i].kind || a[i].corners != b[i].corners) return false;
  }
  return true;
}

std::optional<std::string_view> query_value(std::string_view query, std::string_view key) {
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const std::size_t eq = pair.find('=');
    if (pair.substr(0, eq) == key) {
      return eq == std::string_view::npos ? std::string_view{} : pair.substr(eq + 1);
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return std::nullopt;
}


}  // namespace refmap::daemon::http
