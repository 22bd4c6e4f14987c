#include "slam/map_update.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

#include "slam/reflection.hpp"

namespace refmap::slam {

namespace {

// A pose the object was seen from, with its signed distance from the object's line.
struct Viewpoint {
  Eigen::Vector2f origin;
  float side;  // signed_distance(origin, a, b), never 0
};

struct EraseCount {
  std::size_t cells = 0, far_cells = 0;  // far: of cells, those beyond `depth`
};

bool near_surface(const TsdCell* c) { return c != nullptr && c->weight > 0.0f && c->tsd < 1.0f; }

// A mapped surface: within this fraction of the truncation radius of a zero crossing.
constexpr float kRealSurfaceTsd = 0.5f;
// Kept around a real surface in a mirror's shadow (cells): its zero crossing and the free cells
// in front of it that make it an occupied cell in the export.
constexpr int kKeepBandCells = 3;
// Behind points mark their surroundings as phantom (cells; 4 = 10 cm at 2.5 cm).
constexpr int kPhantomRadiusCells = 4;
// A surface whose mirror image lies this close to a viewpoint is the robot's own reflection (m;
// refmap-sim's robot body is a 0.15 m disc around the scanner).
constexpr float kRobotImageRadius = 0.35f;

// Resets to unknown every known cell that some viewpoint sees through the segment a-b
// (lengthened by margin at each end), down to `depth` behind the line: the union of the
// shadows the segment casts. Beyond `depth`, down to `far_depth`, only the cells that lie near
// a surface whose mirror image across the line lies near a surface too: phantoms of what is in
// front (far_depth <= depth: nothing beyond depth).
// Within `depth`, a surface that no phantom explains is kept with its band (`phantoms`: grid
// cells near a behind point; else a surface whose mirror image is no mapped surface): a wall
// behind a free-standing mirror, seen directly from elsewhere, is real.
EraseCount erase_seen_through(TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                              std::span<const Viewpoint> views, float depth, float far_depth,
                              float margin, const std::unordered_set<std::int64_t>& phantoms,
                              bool keep_unexplained) {
  const Eigen::Vector2f ab = b - a;
  const float length = ab.norm();
  const Eigen::Vector2f u = ab / length;
  const Eigen::Vector2f n(-u.y(), u.x());
  const Eigen::Vector2f a_ext = a - margin * u, b_ext = b + margin * u;

  const float reach = std::max(depth, far_depth);
  // Bounding box of the shadows: each is the quadrilateral a', b', and the rays from the
  // viewpoint through them continued to `reach` behind the line.
  Eigen::Vector2f lo = a_ext.cwiseMin(b_ext), hi = a_ext.cwiseMax(b_ext);
  for (const Viewpoint& v : views) {
    const float k = reach / std::abs(v.side);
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

  EraseCount erased;
  std::size_t last_match = 0;  // neighbouring cells are mostly seen from the same viewpoint
  const auto seen = [&](const Viewpoint& v, const Eigen::Vector2f& c, float s_c) {
    if (s_c * v.side >= 0.0f || std::abs(s_c) > reach) return false;  // not behind for v
    // Where the sight line v -> c crosses the line, as a position along a -> b.
    const Eigen::Vector2f x = v.origin + (c - v.origin) * (v.side / (v.side - s_c));
    const float along = u.dot(x - a);
    return along >= -margin && along <= length + margin;
  };
  const int ts = grid.tile_side();
  const auto key = [&](int ix, int iy) { return static_cast<std::int64_t>(iy) * grid.side() + ix; };
  const auto image_near_surface = [&](const Eigen::Vector2f& c, float s_c) {
    const Eigen::Vector2f image = grid.to_grid(c - 2.0f * s_c * n);
    return near_surface(grid.cell(floor_to_int(image.x()), floor_to_int(image.y())));
  };
  // Pass 1: the real surfaces in the near shadow, and their bands, are kept.
  std::unordered_set<std::int64_t> keep;
  if (keep_unexplained) {
    for (int iy = y0; iy <= y1; ++iy) {
      for (int ix = x0; ix <= x1; ++ix) {
        const TsdCell* cell = grid.cell(ix, iy);
        if (cell == nullptr || cell->weight <= 0.0f || std::abs(cell->tsd) >= kRealSurfaceTsd) continue;
        const Eigen::Vector2f c = grid.cell_centre(ix, iy);
        const float s_c = n.dot(c - a);
        if (std::abs(s_c) > depth || phantoms.contains(key(ix, iy)) || image_near_surface(c, s_c)) continue;
        // A mirror faced squarely shows the robot itself: its image is where the robot stood.
        const Eigen::Vector2f image = c - 2.0f * s_c * n;
        if (std::any_of(views.begin(), views.end(), [&](const Viewpoint& v) {
              return (v.origin - image).squaredNorm() < kRobotImageRadius * kRobotImageRadius;
            })) {
          continue;
        }
        // Its band: the cells on the line through it along the TSD gradient, behind it (tsd <= 0)
        // and in front (tsd > 0), from where it was really seen; free cells on its far side
        // were carved by phantom beams and go.
        const auto tsd_at = [&](int x, int y) {
          const TsdCell* t = grid.cell(x, y);
          return t != nullptr && t->weight > 0.0f ? t->tsd : cell->tsd;
        };
        Eigen::Vector2f front(tsd_at(ix + 1, iy) - tsd_at(ix - 1, iy), tsd_at(ix, iy + 1) - tsd_at(ix, iy - 1));
        if (front.squaredNorm() < 1e-12f) continue;
        front.normalize();
        for (int dy = -kKeepBandCells; dy <= kKeepBandCells; ++dy) {
          for (int dx = -kKeepBandCells; dx <= kKeepBandCells; ++dx) {
            const TsdCell* near = grid.cell(ix + dx, iy + dy);
            if (near == nullptr || near->weight <= 0.0f) continue;
            const float ahead = front.dot(Eigen::Vector2f(static_cast<float>(dx), static_cast<float>(dy)));
            if ((near->tsd <= 0.0f) == (ahead <= 0.0f)) keep.insert(key(ix + dx, iy + dy));
          }
        }
      }
    }
  }
  for (int ty = y0 / ts; ty <= y1 / ts; ++ty) {
    for (int tx = x0 / ts; tx <= x1 / ts; ++tx) {
      if (grid.tile(tx, ty) == nullptr) continue;  // never touched: unknown already
      for (int iy = std::max(y0, ty * ts); iy <= std::min(y1, ty * ts + ts - 1); ++iy) {
        for (int ix = std::max(x0, tx * ts); ix <= std::min(x1, tx * ts + ts - 1); ++ix) {
          const TsdCell* cell = grid.cell(ix, iy);
          if (cell == nullptr || cell->weight <= 0.0f) continue;
          const Eigen::Vector2f c = grid.cell_centre(ix, iy);
          const float s_c = n.dot(c - a);
          const bool far = std::abs(s_c) > depth;
          if (far) {
            if (!near_surface(cell) || !image_near_surface(c, s_c)) continue;
          } else if (keep.contains(key(ix, iy))) {
            continue;
          }
          bool hit = seen(views[last_match], c, s_c);
          for (std::size_t k = 0; !hit && k < views.size(); ++k) {
            if (k != last_match && seen(views[k], c, s_c)) {
              hit = true;
              last_match = k;
            }
          }
          if (!hit) continue;
          *grid.mutable_cell(ix, iy) = TsdCell{};
          ++erased.cells;
          if (far) ++erased.far_cells;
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
    // The cells near the measured phantoms (world frame): never kept as real.
    std::unordered_set<std::int64_t> phantoms;
    if (options.keep_real_behind_mirror) {
      for (const ObjectObservation& obs : observations) {
        for (const Eigen::Vector2f& p : obs.behind) {
          const Eigen::Vector2f g = grid.to_grid(obs.world_from_sensor * p);
          const int gx = floor_to_int(g.x()), gy = floor_to_int(g.y());
          for (int dy = -kPhantomRadiusCells; dy <= kPhantomRadiusCells; ++dy)
            for (int dx = -kPhantomRadiusCells; dx <= kPhantomRadiusCells; ++dx)
              phantoms.insert(static_cast<std::int64_t>(gy + dy) * grid.side() + gx + dx);
        }
      }
    }
    // 2. Erase what the viewpoints saw through the mirror.
    report.erase_depth_m =
        rays.empty() ? options.max_erase_depth_m
                     : std::min(options.max_erase_depth_m, deepest + options.erase_margin_m);
    const EraseCount erased = erase_seen_through(
        grid, a, b, views, report.erase_depth_m,
        options.erase_far_mirrored_surfaces ? options.max_erase_depth_m : 0.0f, margin, phantoms,
        options.keep_real_behind_mirror);
    report.cells_erased = erased.cells;
    report.far_cells_erased = erased.far_cells;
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
