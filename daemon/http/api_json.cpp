#include "daemon/http/api_json.hpp"

#include <cmath>

namespace refmap::daemon::http {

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

}  // namespace refmap::daemon::http
