#include "slam/mirror_region_shadow.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <unordered_set>
#include <vector>

#include "slam/reflection.hpp"

namespace refmap::slam::detail {

namespace {

// A measured beam through the mirror: from where it crossed the line to its phantom end point.
struct PhantomBeam {
  Eigen::Vector2f from, to;
};

bool near_surface(const TsdCell* c) { return c != nullptr && c->weight > 0.0f && c->tsd < 1.0f; }

// One key per signed cell index pair (the grid has no fixed side to multiply by).
std::int64_t cell_key(int ix, int iy) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(static_cast<std::uint32_t>(iy))
                                       << 32 |
                                   static_cast<std::uint32_t>(ix));
}

// A mapped surface: within this fraction of the truncation radius of a zero crossing.
constexpr float kRealSurfaceTsd = 0.5f;
// Kept around a real surface in a mirror's shadow (cells): its zero crossing and the free cells
// in front of it that make it an occupied cell in the export.
constexpr int kKeepBandCells = 3;
// A surface's profile (see surface_front): cells checked in front of it, the share of a measured
// surface's slope (1 / truncation cells) the tsd must rise over them, the noise it may fall back.
constexpr int kSurfaceProfileCells = 3;
constexpr float kSurfaceProfileRise = 0.5f;
constexpr float kSurfaceProfileSlack = 0.03f;
// A step of more than kSurfaceSteepStep slopes per cell must land on at least kSurfaceSteepFront
// slopes of free space (see surface_front).
constexpr float kSurfaceSteepStep = 3.0f;
constexpr float kSurfaceFreeTsd = 0.5f;  // a profile that reached this may end in unknown cells
constexpr float kSurfaceSteepFront = 2.0f;
// The TSD gradient of a measured surface points to the sensors that measured it (tsd is the
// range left along each beam): the front lies within this angle (cos, 60 deg) of some pose.
constexpr float kSurfaceFacing = 0.5f;
// Behind points mark their surroundings as phantom (cells; 4 = 10 cm at 2.5 cm).
constexpr int kPhantomRadiusCells = 4;
// Angle between a fitted mirror line and the true one (rad): end points a few mm off over 0.5 m.
constexpr float kLineAngleError = 0.01f;
constexpr int kImageSearchMaxCells = 12;
// A surface whose mirror image lies within the robot's footprint of a viewpoint (plus the
// image's error: the line's angle error over twice the depth, and one cell) is the robot's own
// reflection; the footprint is MapUpdateOptions::robot_footprint_radius_m.
// Direct sight of a surface in a mirror's shadow: viewpoints at least this far apart (m), within
// this range (m; appendix A: max_range 30); along the sight line every cell before the surface's
// own truncation band is known and at least this far (fraction of the truncation radius) in
// front of any surface: a wall crossed on the way has its zero crossing there, even where free
// space seen from its far side was kept behind it.
constexpr float kDirectViewSpacing = 0.5f;
constexpr float kDirectMaxRange = 30.0f;
constexpr float kDirectMinTsd = 0.3f;
constexpr float kDirectBandMinTsd = -0.2f;
constexpr float kDirectBandRise = 0.25f;
constexpr float kDirectClearance = 0.5f;  // m
constexpr float kDirectHitTsd = 0.15f;
constexpr float kDirectHitCells = 2.0f;
// Sight lines start outside the robot's own body, and never nearer than the scanner's minimum
// range (UTM-30LX-EW data sheet: 0.1 m).
constexpr float kScannerMinRange = 0.1f;

float point_segment_distance(const Eigen::Vector2f& p, const Eigen::Vector2f& a,
                             const Eigen::Vector2f& b) {
  const Eigen::Vector2f ab = b - a;
  const float t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12f), 0.0f, 1.0f);
  return (a + t * ab - p).norm();
}

// Distance between the segments p-q and a-b (0 when they cross).
float segment_distance(const Eigen::Vector2f& p, const Eigen::Vector2f& q, const Eigen::Vector2f& a,
                       const Eigen::Vector2f& b) {
  const auto cross = [](const Eigen::Vector2f& x, const Eigen::Vector2f& y) {
    return x.x() * y.y() - x.y() * y.x();
  };
  const float d1 = cross(q - p, a - p), d2 = cross(q - p, b - p);
  const float d3 = cross(b - a, p - a), d4 = cross(b - a, q - a);
  if (d1 * d2 < 0.0f && d3 * d4 < 0.0f) return 0.0f;
  return std::min({point_segment_distance(p, a, b), point_segment_distance(q, a, b),
                   point_segment_distance(a, p, q), point_segment_distance(b, p, q)});
}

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
                              std::span<const PhantomBeam> phantom_beams, bool keep_unexplained,
                              float robot_radius) {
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
  // Only known cells are erased: the box stops at the allocated partitions.
  const CellBox mapped = grid.allocated_bounds();
  const int x0 = std::max(mapped.min_x, floor_to_int(g_lo.x()));
  const int y0 = std::max(mapped.min_y, floor_to_int(g_lo.y()));
  const int x1 = std::min(mapped.max_x, floor_to_int(g_hi.x()));
  const int y1 = std::min(mapped.max_y, floor_to_int(g_hi.y()));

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
  const auto key = cell_key;
  // The image of c across the line lies near a mapped surface. The estimated line is off the
  // true one by a small angle, which moves the image by twice the depth times that angle: the
  // search disc grows with the depth (a phantom 9 m deep lands up to ~20 cm off its source).
  const auto image_near_surface = [&](const Eigen::Vector2f& c, float s_c) {
    const Eigen::Vector2f image = grid.to_grid(c - 2.0f * s_c * n);
    const int ix = floor_to_int(image.x()), iy = floor_to_int(image.y());
    if (near_surface(grid.cell(ix, iy))) return true;
    const float radius = 2.0f * std::abs(s_c) * kLineAngleError / grid.cell_size();
    const int r = std::min(static_cast<int>(radius), kImageSearchMaxCells);
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (dx * dx + dy * dy <= r * r && near_surface(grid.cell(ix + dx, iy + dy))) return true;
    return false;
  };
  // A mirror faced squarely shows the robot itself: its image is where the robot stood.
  const auto robot_image = [&](const Eigen::Vector2f& c, float s_c) {
    const Eigen::Vector2f image = c - 2.0f * s_c * n;
    return std::any_of(views.begin(), views.end(), [&](const Viewpoint& v) {
      const float radius = robot_radius + 2.0f * std::abs(s_c) * kLineAngleError + grid.cell_size();
      return (v.origin - image).squaredNorm() < radius * radius;
    });
  };
  // A surface cell a viewpoint saw directly: the sight line misses the segment and crosses only
  // cells mapped in front of every surface (known, tsd > 0) up to the cell's own band. A real
  // wall that phantoms happen to overlay (a mirror showing a corridor on the corridor's own end)
  // was seen so; a phantom behind a wall, or seen only through the mirror, never is. Viewpoints
  // thinned to one per kDirectViewSpacing: neighbouring poses see the same.
  std::vector<Eigen::Vector2f> direct_views;
  for (const Viewpoint& v : views) {
    if (std::none_of(direct_views.begin(), direct_views.end(), [&](const Eigen::Vector2f& o) {
          return (o - v.origin).squaredNorm() < kDirectViewSpacing * kDirectViewSpacing;
        })) {
      direct_views.push_back(v.origin);
    }
  }
  const float cell_m = grid.cell_size();
  const float band_m = grid.truncation();
  // The cells measured beams crossed behind the mirror: free there may be their carving.
  const int box_w = x1 - x0 + 1, box_h = y1 - y0 + 1;
  std::vector<std::uint8_t> carved(
      keep_unexplained ? static_cast<std::size_t>(box_w) * static_cast<std::size_t>(box_h) : 0, 0);
  const auto carved_at = [&](int ix, int iy) -> std::uint8_t* {
    if (carved.empty() || ix < x0 || ix > x1 || iy < y0 || iy > y1) return nullptr;
    return &carved[static_cast<std::size_t>(iy - y0) * static_cast<std::size_t>(box_w) +
                   static_cast<std::size_t>(ix - x0)];
  };
  for (const PhantomBeam& beam : phantom_beams) {
    if (carved.empty()) break;
    const float len = (beam.to - beam.from).norm();
    const int n_steps = static_cast<int>(len / (0.5f * cell_m));
    const Eigen::Vector2f step =
        n_steps > 0 ? Eigen::Vector2f((beam.to - beam.from) / static_cast<float>(n_steps))
                    : Eigen::Vector2f::Zero();
    Eigen::Vector2f q = beam.from;
    for (int k = 0; k < n_steps; ++k, q += step) {
      const Eigen::Vector2f g = grid.to_grid(q);
      if (std::uint8_t* m = carved_at(floor_to_int(g.x()), floor_to_int(g.y()))) *m = 1;
    }
  }
  const auto seen_directly = [&](const Eigen::Vector2f& c) {
    for (const Eigen::Vector2f& o : direct_views) {
      const float range = (c - o).norm();
      if (range > kDirectMaxRange || range <= band_m) continue;
      // Not through the mirror, nor close by it: free space near a mirror may have been carved
      // by the beams it reflected (a wall it hides from most poses has holes there).
      if (segment_distance(o, c, a, b) < kDirectClearance) continue;
      // Outside the surface's band: free, in front of any surface. Inside it: tsd only falls
      // towards the surface (a wall crossed just in front would make it rise again behind).
      const Eigen::Vector2f step = (c - o) / range * (0.5f * cell_m);
      const int steps = static_cast<int>((range - 1.5f * cell_m) / (0.5f * cell_m));
      bool clear = true;
      float lowest = 1.0f;
      const float near = std::max(robot_radius, kScannerMinRange);
      const int first = static_cast<int>(near / (0.5f * cell_m));  // free space starts there
      int known = 0;
      Eigen::Vector2f p = o + static_cast<float>(first) * step;
      for (int k = first; k < steps && clear; ++k, p += step) {
        const Eigen::Vector2f g = grid.to_grid(p);
        const TsdCell* t = grid.cell(floor_to_int(g.x()), floor_to_int(g.y()));
        if (t == nullptr || t->weight <= 0.0f) {
          continue;  // a gap between the beams that carved free space: no evidence either way
        }
        ++known;
        if (range - static_cast<float>(k) * 0.5f * cell_m > band_m) {
          const std::uint8_t* m = carved_at(floor_to_int(g.x()), floor_to_int(g.y()));
          clear = t->tsd >= kDirectMinTsd && (m == nullptr || *m == 0);
        } else {
          // Falling only, and the first surface reached is this cell's, not one in front of it.
          const float left = range - static_cast<float>(k) * 0.5f * cell_m;
          clear = t->tsd >= kDirectBandMinTsd && t->tsd <= lowest + kDirectBandRise &&
                  (t->tsd >= kDirectHitTsd || left <= kDirectHitCells * cell_m);
          lowest = std::min(lowest, t->tsd);
        }
      }
      if (clear && known >= (steps - first) / 2) return true;  // mostly mapped, not a guess
    }
    return false;
  };
  // A mapped surface, not a ripple: the cell is a zero crossing (a 4-neighbour has the other
  // sign), and along its TSD gradient the tsd rises steadily in front of it, by the slope of a
  // measured surface, and does not rise behind it. Phantom beams carving free space behind a
  // real wall leave small positive values there that pass |tsd| < kRealSurfaceTsd but no such
  // profile. Returns the unit direction to the front, zero when it is no surface.
  const auto surface_front = [&](int ix, int iy, float tsd) -> Eigen::Vector2f {
    const auto known_tsd = [&](int x, int y, float fallback) {
      const TsdCell* t = grid.cell(x, y);
      return t != nullptr && t->weight > 0.0f ? t->tsd : fallback;
    };
    bool crossing = false;
    for (const auto& d : {std::array<int, 2>{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const TsdCell* t = grid.cell(ix + d[0], iy + d[1]);
      if (t != nullptr && t->weight > 0.0f && (t->tsd > 0.0f) != (tsd > 0.0f)) crossing = true;
    }
    if (!crossing) return Eigen::Vector2f::Zero();
    Eigen::Vector2f front(known_tsd(ix + 1, iy, tsd) - known_tsd(ix - 1, iy, tsd),
                          known_tsd(ix, iy + 1, tsd) - known_tsd(ix, iy - 1, tsd));
    if (front.squaredNorm() < 1e-12f) return Eigen::Vector2f::Zero();
    front.normalize();
    const auto along = [&](int k) {
      const Eigen::Vector2f q = Eigen::Vector2f(static_cast<float>(ix), static_cast<float>(iy)) +
                                static_cast<float>(k) * front;
      const TsdCell* t =
          grid.cell(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
      return t != nullptr && t->weight > 0.0f ? std::optional<float>(t->tsd) : std::nullopt;
    };
    const float slope = 1.0f / static_cast<float>(grid.options().truncation_cells);
    float previous = tsd, first_ahead = tsd;
    for (int k = 1; k <= kSurfaceProfileCells; ++k) {
      const std::optional<float> t = along(k);
      if (!t && k >= 2 && previous >= kSurfaceFreeTsd) break;  // a grazing wall's thin free strip
      if (!t || *t < previous - kSurfaceProfileSlack) return Eigen::Vector2f::Zero();
      if (k == 1) first_ahead = *t;
      previous = *t;
    }
    // Still rising past the first cell ahead, by a measured slope or up to free space: carving
    // behind a wall leaves a plateau near zero there, whatever the step onto it.
    if (previous - first_ahead < std::min(slope, 1.0f - first_ahead) - kSurfaceProfileSlack) {
      return Eigen::Vector2f::Zero();
    }
    // A steep step is a grazing beam's: its free space in front is full at once. A steep step
    // onto a value near zero is a wall's back band beside the carving.
    if (first_ahead - tsd > kSurfaceSteepStep * slope && first_ahead < kSurfaceSteepFront * slope) {
      return Eigen::Vector2f::Zero();
    }
    // Risen by half a measured slope over the cells, and to free space of that much: a ripple
    // behind a wall may rise steeply from its back band but stays near zero.
    const float rise = kSurfaceProfileRise * slope * kSurfaceProfileCells;
    if (previous - tsd < rise || previous < rise) return Eigen::Vector2f::Zero();
    if (const std::optional<float> t = along(-1); t && *t > tsd + kSurfaceProfileSlack)
      return Eigen::Vector2f::Zero();
    // A measured surface faces a pose that measured it; one facing away from every pose (the
    // far side of a wall, carved by beams through the mirror) was drawn from a virtual sensor.
    const Eigen::Vector2f c = grid.cell_centre(ix, iy);
    const bool faces_a_pose =
        std::any_of(direct_views.begin(), direct_views.end(), [&](const Eigen::Vector2f& o) {
          return front.dot(o - c) > kSurfaceFacing * (o - c).norm();
        });
    return faces_a_pose ? front : Eigen::Vector2f::Zero();
  };
  // Pass 1: the real surfaces in the near shadow, and their bands, are kept.
  std::unordered_set<std::int64_t> keep;
  if (keep_unexplained) {
    for (int iy = y0; iy <= y1; ++iy) {
      for (int ix = x0; ix <= x1; ++ix) {
        const TsdCell* cell = grid.cell(ix, iy);
        if (cell == nullptr || cell->weight <= 0.0f || std::abs(cell->tsd) >= kRealSurfaceTsd)
          continue;
        const Eigen::Vector2f c = grid.cell_centre(ix, iy);
        const float s_c = n.dot(c - a);
        if (std::abs(s_c) > depth) continue;
        const Eigen::Vector2f front = surface_front(ix, iy, cell->tsd);
        if (front.isZero()) continue;
        if (phantoms.contains(key(ix, iy)) || image_near_surface(c, s_c) || robot_image(c, s_c)) {
          // Explained by a phantom; still real if a viewpoint saw it directly.
          if (!seen_directly(c)) continue;
        }
        // Its band: the cells on the line through it along the TSD gradient, behind it (tsd <= 0)
        // and in front (tsd > 0), from where it was really seen; free cells on its far side
        // were carved by phantom beams and go.
        for (int dy = -kKeepBandCells; dy <= kKeepBandCells; ++dy) {
          for (int dx = -kKeepBandCells; dx <= kKeepBandCells; ++dx) {
            const TsdCell* near = grid.cell(ix + dx, iy + dy);
            if (near == nullptr || near->weight <= 0.0f) continue;
            const float ahead =
                front.dot(Eigen::Vector2f(static_cast<float>(dx), static_cast<float>(dy)));
            if ((near->tsd <= 0.0f) == (ahead <= 0.0f)) keep.insert(key(ix + dx, iy + dy));
          }
        }
      }
    }
  }
  for (int ty = grid.tile_of(y0); ty <= grid.tile_of(y1); ++ty) {
    for (int tx = grid.tile_of(x0); tx <= grid.tile_of(x1); ++tx) {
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

EraseCount erase_region_shadow(TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                               std::span<const Viewpoint> views,
                               std::span<const ObjectObservation> observations, float deepest,
                               bool have_rays, const MapUpdateOptions& options) {
  // The cells near the measured phantoms (world frame): never kept as real; and the beams
  // that measured them, behind the line.
  std::unordered_set<std::int64_t> phantoms;
  std::vector<PhantomBeam> phantom_beams;
  if (options.keep_real_behind_mirror) {
    for (const ObjectObservation& obs : observations) {
      const Eigen::Vector2f o = obs.world_from_sensor * Eigen::Vector2f::Zero();
      const float o_side = signed_distance(o, a, b);
      for (const Eigen::Vector2f& p : obs.behind) {
        const Eigen::Vector2f w = obs.world_from_sensor * p;
        const float w_side = signed_distance(w, a, b);
        if (o_side * w_side < 0.0f)
          phantom_beams.push_back({o + (w - o) * (o_side / (o_side - w_side)), w});
        const Eigen::Vector2f g = grid.to_grid(w);
        const int gx = floor_to_int(g.x()), gy = floor_to_int(g.y());
        for (int dy = -kPhantomRadiusCells; dy <= kPhantomRadiusCells; ++dy)
          for (int dx = -kPhantomRadiusCells; dx <= kPhantomRadiusCells; ++dx)
            phantoms.insert(cell_key(gx + dx, gy + dy));
      }
    }
  }
  const float depth = have_rays
                          ? std::min(options.max_erase_depth_m, deepest + options.erase_margin_m)
                          : options.max_erase_depth_m;
  EraseCount erased =
      erase_seen_through(grid, a, b, views, depth,
                         options.erase_far_mirrored_surfaces ? options.max_erase_depth_m : 0.0f,
                         options.segment_margin_m, phantoms, phantom_beams,
                         options.keep_real_behind_mirror, options.robot_footprint_radius_m);
  erased.depth = depth;
  return erased;
}

}  // namespace refmap::slam::detail
