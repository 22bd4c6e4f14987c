#include "daemon/run_outputs.hpp"

#include <fstream>

#include "slam/occupancy_export.hpp"

namespace refmap::daemon {

nlohmann::json trajectory_to_json(const std::vector<pipeline::TrajectoryEntry>& trajectory) {
  nlohmann::json poses = nlohmann::json::array();
  for (const auto& e : trajectory) {
    poses.push_back({{"time", static_cast<double>(e.host_time_ns) * 1e-9},
                     {"x", e.pose.x},
                     {"y", e.pose.y},
                     {"yaw", e.pose.yaw},
                     {"sequence", e.sequence},
                     {"sensor_time_ms", e.sensor_time_ms},
                     {"accepted", e.accepted}});
  }
  return {{"frame", "map: the pose of the first scan is the origin"}, {"poses", poses}};
}

nlohmann::json latency_to_json(const pipeline::LatencySummary& s) {
  return {{"count", s.count}, {"median_us", s.median_us}, {"p99_us", s.p99_us},
          {"max_us", s.max_us}, {"mean_us", s.mean_us}};
}

nlohmann::json map_size_to_json(const pipeline::MapSizeStats& m) {
  nlohmann::json extent = nullptr;
  if (!m.empty) extent = {m.extent_m[0], m.extent_m[1], m.extent_m[2], m.extent_m[3]};
  return {{"bytes", m.bytes},
          {"peak_bytes", m.peak_bytes},
          {"tiles", m.tiles},
          {"refused_cells", m.refused_cells},
          {"extent_m", extent}};
}

nlohmann::json stats_to_json(const pipeline::PipelineStats& s) {
  return {{"scans_in", s.scans_in},
          {"processed", s.slam.processed},
          {"dropped", s.dropped_total()},
          {"dropped_no_buffer", s.dropped_no_buffer},
          {"dropped_before_prefilter", s.prefilter.dropped},
          {"dropped_before_slam", s.slam.dropped},
          {"refused", s.refused},
          {"rejected_registrations", s.rejected_registrations},
          {"relocalisations", s.relocalisations},
          {"wide_searches", s.wide_searches},
          {"map_edits", s.map_edits},
          {"object_updates", s.object_updates},
          {"mirror_filtered_points", s.mirror_filtered_points},
          {"map", map_size_to_json(s.map)},
          {"latency",
           {{"prefilter", latency_to_json(s.prefilter.latency)},
            {"slam", latency_to_json(s.slam.latency)},
            {"raycast", latency_to_json(s.raycast)},
            {"registration", latency_to_json(s.registration)},
            {"push", latency_to_json(s.push)}}}};
}

std::string write_run_outputs(const std::filesystem::path& dir, const pipeline::Pipeline2d& pipeline,
                              const nlohmann::json& run_info) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return "cannot create " + dir.string() + ": " + ec.message();
  if (const auto grid = pipeline.occupancy()) {
    if (!slam::write_map(*grid, dir / "map")) return "cannot write " + (dir / "map.pgm").string();
  }
  const auto write_json = [&](const std::string& name, const nlohmann::json& j) {
    return slam::write_text(dir / name, j.dump(1) + "\n");
  };
  if (!write_json("trajectory.json", trajectory_to_json(pipeline.trajectory()))) {
    return "cannot write " + (dir / "trajectory.json").string();
  }
  nlohmann::json run = run_info;
  run["stats"] = stats_to_json(pipeline.stats());
  if (!write_json("run.json", run)) return "cannot write " + (dir / "run.json").string();
  return {};
}

}  // namespace refmap::daemon
