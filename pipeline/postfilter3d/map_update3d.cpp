// The 3D map update after a Post-Filter run (docs/postfilter3d.md, "Map update"): the 2D rules
// (docs/map-update.md) on the one OctoMap.
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "pipeline/postfilter3d/direction_cells.hpp"
#include "pipeline/postfilter3d/postfilter3d.hpp"
#include "pipeline/postfilter3d/ray_geometry.hpp"
#include "pipeline/postfilter3d/reflection_plane.hpp"
#include "slam/map3d/occupancy_map3d.hpp"

namespace refmap::pipeline::postfilter3d {

namespace {

slam3d::PlanarQuad quad_of(const Classified3d& o) {
  slam3d::PlanarQuad q;
  for (std::size_t i = 0; i < 4; ++i) q.corners[i] = o.corners[i].cast<double>();
  return q;
}

// The optical centres that looked at the object: every line origin, on its front side, of the
// sweeps that had echoes in its direction; one per 5 cm cell (the cones from points that close
// together cover the same voxels).
std::vector<Eigen::Vector3d> viewpoints_of(const Classified3d& o, const SweepHistory3d& history) {
  std::map<std::tuple<int, int, int>, Eigen::Vector3d> cells;
  for (const HistorySweep3& s : history.sweeps()) {
    if (o.rect.signed_distance(s.origin) <= 0.0f) continue;
    if (!DirectionCells::seen(s.viewed_bits, s.origin, o.rect.centre)) continue;
    for (const Eigen::Vector3f& v : s.line_origins) {
      if (o.rect.signed_distance(v) <= 0.0f) continue;
      const auto key = std::make_tuple(static_cast<int>(std::floor(v.x() / 0.05f)),
                                       static_cast<int>(std::floor(v.y() / 0.05f)),
                                       static_cast<int>(std::floor(v.z() / 0.05f)));
      cells.emplace(key, v.cast<double>());
    }
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(cells.size());
  for (const auto& [key, v] : cells) out.push_back(v);
  return out;
}

ReflectionFitOptions reflection_fit_options(const PostFilter3dOptions& options) {
  ReflectionFitOptions f;
  f.pair_m = options.reflect_pair_m;
  f.min_pairs = options.reflect_min_pairs;
  f.max_angle_rad = options.reflect_max_angle_rad;
  f.max_offset_m = options.reflect_max_offset_m;
  return f;
}

}  // namespace

MapUpdate3dStats apply_map_update(const std::vector<Classified3d>& objects,
                                  const SweepHistory3d& history, slam3d::OccupancyMap3d& map,
                                  const PostFilter3dOptions& options,
                                  RunProgress* progress_or_null) {
  RunProgress unwatched;
  RunProgress& progress = progress_or_null != nullptr ? *progress_or_null : unwatched;
  MapUpdate3dStats stats;
  const float eps = options.classify.vision_cone_threshold_m;

  // 1. Clear behind mirrors first: a surface inserted before would lose its voxels whose centres
  //    lie just behind the plane.
  progress.begin("map update: clearing behind mirrors", "objects", objects.size());
  for (const Classified3d& o : objects) {
    progress.advance();
    if (o.kind != ObjectKind::kMirror) continue;
    const std::vector<Eigen::Vector3d> views = viewpoints_of(o, history);
    stats.viewpoints += views.size();
    stats.cleared_voxels += map.clear_behind(quad_of(o), views, options.clear_depth_m);
  }

  // 2. The echoes behind each object, as its beams went: mirrored ones put back where they really
  //    are (free space along the reflected path), those behind a pane inserted from their origin.
  const bool any_mirror = std::any_of(objects.begin(), objects.end(),
                                      [](const Classified3d& o) { return o.kind == ObjectKind::kMirror; });
  const std::vector<Eigen::Vector3f> valid =
      any_mirror && options.reflect_fit ? history.valid_centroids() : std::vector<Eigen::Vector3f>{};
  progress.begin("map update: re-inserting the echoes behind objects", "objects", objects.size());
  for (const Classified3d& o : objects) {
    progress.advance();
    if (o.kind == ObjectKind::kUnknown) continue;
    std::vector<Eigen::Vector3f> behind, origins;
    std::map<std::tuple<float, float, float>, std::vector<Eigen::Vector3f>> through_glass;  // by origin
    for (const HistorySweep3& s : history.sweeps()) {
      for (const HistoryPoint3& p : s.points) {
        const auto c = cross_plane(o.rect, p.origin, p.point);
        if (!c || c->behind_m <= eps || !inside(o.rect, c->uv, 0.0f)) continue;
        if (o.kind == ObjectKind::kMirror) {
          behind.push_back(p.point);
          origins.push_back(p.origin);
        } else {
          through_glass[{p.origin.x(), p.origin.y(), p.origin.z()}].push_back(p.point);
        }
      }
    }
    if (!behind.empty()) {
      // Folded across the plane that puts them onto what the sweeps saw directly, if one fits.
      PlaneRect fold = o.rect;
      if (options.reflect_fit) {
        const ReflectionFit fit = fit_reflection_plane(o.rect, behind, valid, reflection_fit_options(options));
        if (fit.refined) {
          fold = fit.rect;
          ++stats.refitted_mirrors;
        }
      }
      std::vector<Eigen::Vector3f> hits, real;
      hits.reserve(behind.size());
      real.reserve(behind.size());
      for (std::size_t i = 0; i < behind.size(); ++i) {
        const Eigen::Vector3f r = prefilter3d::reflect_across(fold, behind[i]);
        if ((r - origins[i]).norm() < options.self_radius_m) {
          ++stats.self_points;
          continue;
        }
        const auto c = cross_plane(fold, origins[i], behind[i]);
        if (!c) continue;
        hits.push_back(c->at);
        real.push_back(r);
      }
      map.insert_reflected(hits, real);
      stats.reflected_points += hits.size();
    }
    for (const auto& [origin, points] : through_glass) {
      map.insert_sweep(points, Eigen::Vector3d(std::get<0>(origin), std::get<1>(origin), std::get<2>(origin)));
      stats.glass_points += points.size();
    }
  }

  // 3. Surfaces last: the rays above passed through them.
  progress.begin("map update: inserting the surfaces", "objects", 0);
  for (const Classified3d& o : objects) {
    if (o.kind == ObjectKind::kUnknown) continue;
    stats.surface_voxels += map.insert_surface(quad_of(o));
  }
  progress.end();
  return stats;
}

}  // namespace refmap::pipeline::postfilter3d
