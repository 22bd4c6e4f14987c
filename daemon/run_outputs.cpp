#include "daemon/run_outputs.hpp"

#include "pipeline/trajectory_tum.hpp"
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
          {"live_updates",  // issue 15: live map updates written in slices (docs/map-update.md)
           {{"map_copies", s.live_updates.map_copies},
            {"applied", s.live_updates.updates_applied},
            {"conflicted", s.live_updates.updates_conflicted},
            {"dropped", s.live_updates.updates_dropped},
            {"cells_applied", s.live_updates.cells_applied},
            {"cells_conflicted", s.live_updates.cells_conflicted},
            {"slices", s.live_updates.slices},
            {"surfaces_forced", s.live_updates.surfaces_forced},
            {"slice_latency", latency_to_json(s.live_updates.slice_latency)}}},
          {"map", map_size_to_json(s.map)},
          {"latency",
           {{"prefilter", latency_to_json(s.prefilter.latency)},
            {"slam", latency_to_json(s.slam.latency)},
            {"raycast", latency_to_json(s.raycast)},
            {"registration", latency_to_json(s.registration)},
            {"push", latency_to_json(s.push)}}}};
}

bool add_run_outputs(OutputSet& out, const pipeline::Pipeline2d& pipeline, const nlohmann::json& run_info) {
  if (const auto grid = pipeline.occupancy()) {
    if (!out.add("map.pgm", slam::to_pgm(*grid)) || !out.add("map.yaml", slam::to_map_yaml(*grid, "map.pgm"))) {
      return false;
    }
  }
  const auto trajectory = pipeline.trajectory();
  if (!out.add("trajectory.json", trajectory_to_json(trajectory).dump(1) + "\n")) return false;
  // The same poses for evo and the TUM tools (docs/refmapd.md, "Outputs").
  if (!out.add("trajectory.tum", pipeline::to_tum(trajectory))) return false;
  nlohmann::json run = run_info;
  run["stats"] = stats_to_json(pipeline.stats());
  return out.add("run.json", run.dump(1) + "\n");
}

std::uint64_t output_bytes_bound(const slam::TsdGridOptions& grid, bool three_d) {
  // map.pgm: one byte per cell of the whole grid (its largest crop) plus a short header.
  const std::uint64_t side = 1ull << grid.size_exp;
  const std::uint64_t map = side * side + 4096;
  // The JSON files: trajectory.json takes about 150 bytes a pose, 16 MiB hold ~100,000 poses
  // (40 minutes at 40 scans/s); objects.json at most 20,000 back-projected points.
  constexpr std::uint64_t kJson = 16ull << 20;
  // trajectory.tum: at most ~75 bytes a pose (a 20-digit time, two coordinates, two quaternion
  // components), 8 MiB for the same ~100,000 poses.
  constexpr std::uint64_t kTum = 8ull << 20;
  // 3D: map3d.bt and cloud.pcd of a building-sized OctoMap.
  constexpr std::uint64_t k3d = 64ull << 20;
  return map + kJson + kTum + (three_d ? k3d : 0);
}

}  // namespace refmap::daemon
