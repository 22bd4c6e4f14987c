#include "slam/map_update.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <unordered_set>

#include "slam/mirror_region_shadow.hpp"
#include "slam/reflection.hpp"

namespace refmap::slam {

namespace {

// True when the line of segment a -> b goes on as a measured surface beside one of its ends: a
// cell and a half beyond the end (clear of its own cell), the cell behind the line (from
// `front`) is known and negative, the band behind a wall's surface. A mirror there hangs on the
// wall.
bool hangs_on_a_wall(const TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                     const Eigen::Vector2f& front) {
  const float cell = grid.cell_size();
  const Eigen::Vector2f u = (b - a).normalized();
  const auto in_a_band = [&](const Eigen::Vector2f& beside) {
    const TsdCell* c = grid.cell_at(beside - cell * front);
    return c != nullptr && c->weight > 0.0f && c->tsd < 0.0f;
  };
  return in_a_band(a - 1.5f * cell * u) || in_a_band(b + 1.5f * cell * u);
}

// The shadow as the rays through the mirror (MirrorShadow::kRays): the observations' behind
// points (their sight lines from the scan's pose) and the history's sight lines.
ShadowEraseCount erase_rays_shadow(TsdGrid& grid, const Eigen::Vector2f& a,
                                   const Eigen::Vector2f& b,
                                   std::span<const ObjectObservation> observations,
                                   const MirrorEvidence& evidence,
                                   const MapUpdateOptions& options) {
  std::vector<SightLine> through(evidence.through.begin(), evidence.through.end());
  for (const ObjectObservation& obs : observations) {
    const Eigen::Vector2f o = obs.world_from_sensor * Eigen::Vector2f::Zero();
    for (const Eigen::Vector2f& p : obs.behind)
      through.push_back({o, obs.world_from_sensor * p, 0.0f});
  }
  ShadowOptions shadow;
  shadow.segment_margin_m = options.segment_margin_m;
  return erase_mirror_shadow(grid, a, b, through, evidence.direct, shadow);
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
  if (!(robot_footprint_radius_m >= 0.0f && robot_footprint_radius_m <= 5.0f)) {
    return "robot_footprint_radius_m must be in [0, 5]";
  }
  if (!(surface.core_cells >= 0.0f) || !std::isfinite(surface.core_cells)) {
    return "surface.core_cells must be a finite number >= 0";
  }
  return {};
}

namespace {

// A pane's surface rewrites the truncation band on both sides of it (rho, 25 cm), and behind a
// pane that band is not a shadow: the beams through the pane measured what stands there (a
// cabinet 10 cm behind the glass). A TSD value is the distance to the nearest surface, so each
// band cell off the pane's sheet within rho of such beams' end points takes the smaller of the
// pane's value and the end points' (range to the end - range to the cell) / rho, averaged over
// the beams through the cell as the grid fuses them: the end points' crossing comes back, the
// sheet (s in [-core, 0] from the front face) is not touched. End points within the range
// noise of the sheet are left out.
void restore_behind_glass(TsdGrid& grid, const ForcedSurface& pane,
                          std::span<const ObjectObservation> observations, float margin) {
  const Eigen::Vector2f u = (pane.b - pane.a).normalized();
  Eigen::Vector2f n(-u.y(), u.x());
  if (n.dot(pane.side_normal) < 0.0f) n = -n;  // towards the front face, as force_surface
  const float cell = grid.cell_size();
  const float rho = grid.truncation();
  const float core = pane.options.core_cells * cell;
  const float noise = grid.options().noise;
  const float length = (pane.b - pane.a).norm();
  struct Sum {
    float value = 0.0f;
    int beams = 0;
  };
  std::unordered_map<std::uint64_t, Sum> sums;
  const auto key = [](int ix, int iy) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) |
           static_cast<std::uint32_t>(iy);
  };
  for (const ObjectObservation& obs : observations) {
    const Eigen::Vector2f origin = obs.world_from_sensor * Eigen::Vector2f::Zero();
    for (const Eigen::Vector2f& p : obs.behind) {
      if (!beam_crossing_to(obs.world_from_sensor, p, pane.a, pane.b, margin)) continue;
      const Eigen::Vector2f end = obs.world_from_sensor * p;
      // Within the range noise (appendix A) of the sheet an end point is the pane's own echo:
      // a crossing there would be the double wall the band is written against.
      const float s_end = n.dot(end - pane.a);
      const bool from_front = n.dot(origin - pane.a) > 0.0f;
      if (from_front ? s_end > -core - noise : s_end < noise) continue;
      const float range = (end - origin).norm();
      const Eigen::Vector2f dir = (end - origin) / range;
      std::uint64_t last = ~0ull;
      for (float t = range - rho; t <= range + rho; t += 0.5f * cell) {
        const Eigen::Vector2f c = origin + t * dir;
        const float s = n.dot(c - pane.a), along = u.dot(c - pane.a);
        const bool in_band = std::abs(s) <= rho && (s > 0.0f || s < -core);  // off the sheet
        if (!in_band || along < 0.0f || along > length) continue;
        const Eigen::Vector2f g = grid.to_grid(c);
        const int ix = static_cast<int>(std::floor(g.x())),
                  iy = static_cast<int>(std::floor(g.y()));
        if (key(ix, iy) == last) continue;  // once per beam and cell
        last = key(ix, iy);
        const Eigen::Vector2f centre = grid.cell_centre(ix, iy);
        Sum& sum = sums[last];
        sum.value += std::clamp((range - dir.dot(centre - origin)) / rho, -1.0f, 1.0f);
        ++sum.beams;
      }
    }
  }
  for (const auto& [k, sum] : sums) {
    const int ix = static_cast<int>(static_cast<std::uint32_t>(k >> 32));
    const int iy = static_cast<int>(static_cast<std::uint32_t>(k & 0xffffffffu));
    TsdCell* c = grid.mutable_cell(ix, iy);
    if (c == nullptr || c->weight <= 0.0f) continue;
    c->tsd = std::min(c->tsd, sum.value / static_cast<float>(sum.beams));
  }
}

// True when the map already holds a surface that `leg` would pass through before its end: the
// field turns from in front of a surface (positive) to behind one (negative) more than the
// truncation radius short of the range. Light does not pass a wall, so a true point found there
// is a wrong put-back (a beam that passed beside the mirror's end within its footprint, or one
// that met a reflector no one knows), and pushing it would carve free space through the wall.
// The field's own cells, one a cell along the leg (the band behind a surface is at least the
// noise band deep, two cells, so a crossing is not stepped over); an unknown cell between
// them is no crossing.
bool hidden_by_known_surface(const TsdGrid& grid, const BeamLeg& leg) {
  const float step = grid.cell_size();
  const float stop = leg.range - grid.truncation();
  bool in_front = false;  // the cell before was known and positive
  for (float t = step; t < stop; t += step) {
    const TsdCell* c = grid.cell_at(leg.origin + t * leg.direction);
    const bool known = c != nullptr && c->weight > 0.0f;
    if (in_front && known && c->tsd < 0.0f) return true;
    in_front = known && c->tsd > 0.0f;
  }
  return false;
}

// A mirror (steps 1-3 of the header): the behind points back-projected, followed through the
// other mirrors they meet; what was seen through the mirror erased; the true points integrated
// along their last reflected leg.
void update_mirror(TsdGrid& grid, const ReflectiveObject& object,
                   std::span<const ObjectObservation> observations,
                   std::span<const detail::Viewpoint> views, const MapUpdateOptions& options,
                   const MirrorEvidence& evidence, MapUpdateReport& report) {
  const Eigen::Vector2f a = object.a, b = object.b;
  const float margin = options.segment_margin_m;
  // 1. Back-project first (only to know the depth); integrate after the erase.
  struct Ray {
    Pose2 from_mirror;  // at the last hit point, heading along the reflected beam
    float range;        // m: last mirror -> true point
    float increment;    // rad: angular step giving the real footprint at the true point
  };
  std::vector<Ray> rays;
  float deepest = 0.0f;
  // This mirror first, then the others: a beam between facing mirrors meets this one again.
  std::vector<MirrorSegment> mirrors{{a, b}};
  mirrors.insert(mirrors.end(), evidence.mirrors.begin(), evidence.mirrors.end());
  for (const ObjectObservation& obs : observations) {
    for (const Eigen::Vector2f& p : obs.behind) {
      const auto bp = back_project(obs.world_from_sensor, p, a, b, margin);
      if (!bp || !(bp->range_beyond > 0.0f)) {
        ++report.points_rejected;
        continue;
      }
      deepest = std::max(deepest, std::abs(signed_distance(bp->true_point, a, b)));
      // Reflected again by each other mirror it meets: only the last leg ends at a surface.
      const BeamLeg leg = follow_reflections({bp->mirror_point, bp->direction, bp->range_beyond},
                                             mirrors, margin, /*leaving=*/0);
      if (hidden_by_known_surface(grid, leg)) {
        ++report.points_hidden;
        continue;
      }
      const double yaw = std::atan2(leg.direction.y(), leg.direction.x());
      const float total = bp->range_to_mirror + bp->range_beyond;
      rays.push_back({{leg.origin.x(), leg.origin.y(), yaw},
                      leg.range,
                      obs.beam_increment * total / leg.range});
      report.points_rebounced += leg.bounces > 0 ? 1 : 0;
    }
  }
  // 2. Erase what was seen through the mirror.
  if (options.mirror_shadow == MirrorShadow::kRays) {
    report.shadow = erase_rays_shadow(grid, a, b, observations, evidence, options);
    report.cells_erased = report.shadow.erased + report.shadow.freed;
  } else {
    const detail::EraseCount erased = detail::erase_region_shadow(grid, a, b, views, observations,
                                                                  deepest, !rays.empty(), options);
    report.erase_depth_m = erased.depth;
    report.cells_erased = erased.cells;
    report.far_cells_erased = erased.far_cells;
  }
  // 3. The true points, along the reflected beams from the (last) mirror on.
  for (const Ray& r : rays) {
    const Eigen::Vector2f end(r.range, 0.0f);
    grid.push(std::span<const Eigen::Vector2f>(&end, 1), r.from_mirror, r.increment);
  }
  report.points_integrated = static_cast<int>(rays.size());
}

// Glass: the held-back points from their own poses; the beam's free space is real. Light through
// the pane that then meets a mirror is reflected there: its point is that mirror's phantom, not
// what stands behind the pane, and is not written.
void integrate_through_pane(TsdGrid& grid, const ReflectiveObject& pane,
                            std::span<const ObjectObservation> observations, float margin,
                            std::span<const MirrorSegment> mirrors, MapUpdateReport& report) {
  std::vector<Eigen::Vector2f> through;
  for (const ObjectObservation& obs : observations) {
    through.clear();
    for (const Eigen::Vector2f& p : obs.behind) {
      const auto crossing = beam_crossing_to(obs.world_from_sensor, p, pane.a, pane.b, margin);
      if (!crossing) {
        ++report.points_rejected;
        continue;
      }
      const Eigen::Vector2f end = obs.world_from_sensor * p;
      const Eigen::Vector2f beyond = end - crossing->point;
      const bool mirrored =
          std::any_of(mirrors.begin(), mirrors.end(), [&](const MirrorSegment& m) {
            return beam_crossing(crossing->point, beyond, m.a, m.b, beyond.norm(), margin)
                .has_value();
          });
      if (mirrored) {
        ++report.points_mirrored_beyond;
        continue;
      }
      through.push_back(p);
    }
    grid.push(through, obs.world_from_sensor, obs.beam_increment);
    report.points_integrated += static_cast<int>(through.size());
  }
}

}  // namespace

MapUpdateReport apply_object_update(TsdGrid& grid, const ReflectiveObject& object,
                                    std::span<const ObjectObservation> observations,
                                    const MapUpdateOptions& options,
                                    const MirrorEvidence& evidence) {
  MapUpdateReport report;
  if (report.error = options.validate(); !report.error.empty()) return report;
  const Eigen::Vector2f a = object.a, b = object.b;
  if (!a.allFinite() || !b.allFinite() || (b - a).norm() < 1e-3f) {
    report.error = "object segment shorter than 1 mm or not finite";
    return report;
  }
  const float margin = options.segment_margin_m;

  std::vector<detail::Viewpoint> views;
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
    update_mirror(grid, object, observations, views, options, evidence, report);
  } else {
    integrate_through_pane(grid, object, observations, margin, evidence.mirrors, report);
  }
  // 4. The surface, last (see the header). A mirror's back face is written unless the mirror
  // hangs on a wall (its line goes on as a measured surface beside an end) and no pose saw it
  // from behind: the back then lies inside the wall.
  ForceSurfaceOptions surface = options.surface;
  if (object.kind == ObjectKind::kMirror) {
    const bool seen_from_behind = std::any_of(
        views.begin(), views.end(),
        [&](const detail::Viewpoint& v) { return (v.side > 0.0f) != (front_votes >= 0); });
    surface.back_face = seen_from_behind || !hangs_on_a_wall(grid, a, b, front);
  }
  if (object.kind == ObjectKind::kGlass) surface.remnants_after_band = true;
  report.surface = {a, b, front, surface};
  std::vector<Eigen::Vector2i> remnants;
  force_surface(grid, report.surface, remnants);
  if (object.kind == ObjectKind::kGlass) {
    restore_behind_glass(grid, report.surface, observations, margin);
    clear_unjoined_remnants(grid, report.surface, remnants);
    report.surface.options.remnants_after_band = false;  // forced again: no band, no remnants
  }
  return report;
}

}  // namespace refmap::slam
