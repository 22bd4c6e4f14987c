#include "slam/map_update.hpp"

#include <algorithm>
#include <cmath>

#include "slam/reflection.hpp"

namespace refmap::slam {

namespace {

// A pose the object was seen from, with its signed distance from the object's line.
struct Viewpoint {
  Eigen::Vector2f origin;
  float side;  // signed_distance(origin, a, b), never 0
};

// Resets to unknown every known cell that some viewpoint sees through the segment a-b
// (lengthened by margin at each end), down to `depth` behind the line: the union of the
// shadows the segment casts. Returns the number of cells reset.
std::size_t erase_seen_through(TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                               std::span<const Viewpoint> views, float depth, float margin) {
  const Eigen::Vector2f ab = b - a;
  const float length = ab.norm();
  const Eigen::Vector2f u = ab / length;
  const Eigen::Vector2f n(-u.y(), u.x());
  const Eigen::Vector2f a_ext = a - margin * u, b_ext = b + margin * u;

  // Bounding box of the shadows: each is the quadrilateral a', b', and the rays from the
  // viewpoint through them continued to `depth` behind the line.
  Eigen::Vector2f lo = a_ext.cwiseMin(b_ext), hi = a_ext.cwiseMax(b_ext);
  for (const Viewpoint& v : views) {
    const float k = depth / std::abs(v.side);
    for (const Eigen::Vector2f& e : {a_ext, b_ext}) {
      const Eigen::Vector2f far = e + (e - v.origin) * k;
      lo = lo.cwiseMin(far);
      hi = hi.cwiseMax(far);
    }
  }
  const Eigen::Vector2f g_lo = grid.to_grid(lo), g_hi = grid.to_grid(hi);
  const float side_max = static_cast<float>(grid.side() - 1);
  const int x0 = static_cast<int>(std::clamp(std::floor(g_lo.x()), 0.0f, side_max));
  const int y0 = static_cast<int>(std::clamp(std::floor(g_lo.y()), 0.0f, side_max));
  const int x1 = static_cast<int>(std::clamp(std::floor(g_hi.x()), 0.0f, side_max));
  const int y1 = static_cast<int>(std::clamp(std::floor(g_hi.y()), 0.0f, side_max));

  std::size_t erased = 0;
  std::size_t last_match = 0;  // neighbouring cells are mostly seen from the same viewpoint
  const auto seen = [&](const Viewpoint& v, const Eigen::Vector2f& c, float s_c) {
    if (s_c * v.side >= 0.0f || std::abs(s_c) > depth) return false;  // not behind for v
    // Where the sight line v -> c crosses the line, as a position along a -> b.
    const Eigen::Vector2f x = v.origin + (c - v.origin) * (v.side / (v.side - s_c));
    const float along = u.dot(x - a);
    return along >= -margin && along <= length + margin;
  };
  const int ts = grid.tile_side();
  for (int ty = y0 / ts; ty <= y1 / ts; ++ty) {
    for (int tx = x0 / ts; tx <= x1 / ts; ++tx) {
      if (grid.tile(tx, ty) == nullptr) continue;  // never touched: unknown already
      for (int iy = std::max(y0, ty * ts); iy <= std::min(y1, ty * ts + ts - 1); ++iy) {
        for (int ix = std::max(x0, tx * ts); ix <= std::min(x1, tx * ts + ts - 1); ++ix) {
          const TsdCell* cell = grid.cell(ix, iy);
          if (cell == nullptr || cell->weight <= 0.0f) continue;
          const Eigen::Vector2f c = grid.cell_centre(ix, iy);
          const float s_c = n.dot(c - a);
          bool hit = seen(views[last_match], c, s_c);
          for (std::size_t k = 0; !hit && k < views.size(); ++k) {
            if (k != last_match && seen(views[k], c, s_c)) {
              hit = true;
              last_match = k;
            }
          }
          if (!hit) continue;
          *grid.mutable_cell(ix, iy) = TsdCell{};
          ++erased;
        }
      }
    }
  }
  return erased;
}

}  // namespace

std::string MapUpdateOptions::validate() const {
  if (!(segment_margin_m >= 0.0f) || !std::isfinite(segment_margin_m)) {
    return "segment_margin_m must be a finite number >= 0";
  }
  if (!(erase_margin_m >= 0.0f) || !std::isfinite(erase_margin_m)) {
    return "erase_margin_m must be a finite number >= 0";
  }
  if (!(max_erase_depth_m > 0.0f) || !std::isfinite(max_erase_depth_m)) {
    return "max_erase_depth_m must be a finite number > 0";
  }
  if (!(surface.core_cells >= 0.0f) || !std::isfinite(surface.core_cells)) {
    return "surface.core_cells must be a finite number >= 0";
  }
  return {};
}

MapUpdateReport apply_object_update(TsdGrid& grid, const ReflectiveObject& object,
                                    std::span<const ObjectObservation> observations,
                                    const MapUpdateOptions& options) {
  MapUpdateReport report;
  if (report.error = options.validate(); !report.error.empty()) return report;
  const Eigen::Vector2f a = object.a, b = object.b;
  if (!a.allFinite() || !b.allFinite() || (b - a).norm() < 1e-3f) {
    report.error = "object segment shorter than 1 mm or not finite";
    return report;
  }
  const float margin = options.segment_margin_m;

  std::vector<Viewpoint> views;
  views.reserve(observations.size());
  int front_votes = 0;  // + left of a -> b, - right
  for (const ObjectObservation& obs : observations) {
    const Eigen::Vector2f o = obs.world_from_sensor * Eigen::Vector2f::Zero();
    const float side = signed_distance(o, a, b);
    if (!o.allFinite() || std::abs(side) < 1e-3f) continue;  // on the line: sees nothing through
    views.push_back({o, side});
    front_votes += side > 0.0f ? 1 : -1;
  }
  if (views.empty()) {
    report.error = "no observation off the object's line";
    return report;
  }
  report.observations_used = static_cast<int>(views.size());
  const Eigen::Vector2f u = (b - a).normalized();
  const Eigen::Vector2f left(-u.y(), u.x());
  const Eigen::Vector2f front = front_votes >= 0 ? left : Eigen::Vector2f(-left);

  if (object.kind == ObjectKind::kMirror) {
    // 1. Back-project first (only to know the depth); integrate after the erase.
    struct Ray {
      Pose2 from_mirror;  // at the hit point, heading along the reflected beam
      float range;        // m: mirror -> true point
      float increment;    // rad: angular step giving the real footprint at the true point
    };
    std::vector<Ray> rays;
    float deepest = 0.0f;
    for (const ObjectObservation& obs : observations) {
      for (const Eigen::Vector2f& p : obs.behind) {
        const auto bp = back_project(obs.world_from_sensor, p, a, b, margin);
        if (!bp || !(bp->range_beyond > 0.0f)) {
          ++report.points_rejected;
          continue;
        }
        deepest = std::max(deepest, std::abs(signed_distance(bp->true_point, a, b)));
        const double yaw = std::atan2(bp->direction.y(), bp->direction.x());
        const float total = bp->range_to_mirror + bp->range_beyond;
        rays.push_back({{bp->mirror_point.x(), bp->mirror_point.y(), yaw},
                        bp->range_beyond,
                        obs.beam_increment * total / bp->range_beyond});
      }
    }
    // 2. Erase what the viewpoints saw through the mirror.
    report.erase_depth_m =
        rays.empty() ? options.max_erase_depth_m
                     : std::min(options.max_erase_depth_m, deepest + options.erase_margin_m);
    report.cells_erased = erase_seen_through(grid, a, b, views, report.erase_depth_m, margin);
    // 3. The true points, along the reflected beams from the mirror on.
    for (const Ray& r : rays) {
      const Eigen::Vector2f end(r.range, 0.0f);
      grid.push(std::span<const Eigen::Vector2f>(&end, 1), r.from_mirror, r.increment);
    }
    report.points_integrated = static_cast<int>(rays.size());
  } else {
    // Glass: the held-back points from their own poses; the beam's free space is real.
    std::vector<Eigen::Vector2f> through;
    for (const ObjectObservation& obs : observations) {
      through.clear();
      for (const Eigen::Vector2f& p : obs.behind) {
        if (beam_crossing_to(obs.world_from_sensor, p, a, b, margin)) {
          through.push_back(p);
        } else {
          ++report.points_rejected;
        }
      }
      grid.push(through, obs.world_from_sensor, obs.beam_increment);
      report.points_integrated += static_cast<int>(through.size());
    }
  }
  // 4. The surface, last (see the header).
  force_surface(grid, a, b, front, options.surface);
  return report;
}

}  // namespace refmap::slam
