#include "tools/eval/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "daemon/image/bitmap_font.hpp"
#include "tools/eval/segment_distance.hpp"

namespace refmap::eval {

namespace {

using image::Rgb;
namespace colour = plot_colour;

bool near_truth(const Eigen::Vector2d& p, std::span<const TruthSegment> surfaces, double tol) {
  return std::any_of(surfaces.begin(), surfaces.end(), [&](const TruthSegment& s) {
    return point_segment_distance(p, s.a, s.b) <= tol;
  });
}

Rgb truth_colour(SurfaceCategory c) {
  switch (c) {
    case SurfaceCategory::Mirror:
      return colour::kTruthMirror;
    case SurfaceCategory::Glass:
      return colour::kTruthGlass;
    case SurfaceCategory::BehindGlass:
      return colour::kTruthBehindGlass;
    case SurfaceCategory::Wall:
      break;
  }
  return colour::kTruthWall;
}

Rgb found_colour(const std::string& kind) {
  if (kind == "mirror") return colour::kFoundMirror;
  if (kind == "glass") return colour::kFoundGlass;
  return colour::kFoundOther;
}

// The scene-frame box of the truth, the map and the true path.
void extent(const RunArtifacts& run, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
  lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  const auto add = [&](const Eigen::Vector2d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const TruthSegment& s : run.surfaces) {
    add(s.a);
    add(s.b);
  }
  // The map's outer corners (not its cell centres): with an identity alignment the picture's
  // pixels then sit on the map's cells.
  const OccupancyMap& m = run.map;
  if (m.width > 0 && m.height > 0) {
    const double c = std::cos(m.origin_yaw), s = std::sin(m.origin_yaw);
    for (const double cx : {0.0, m.width * m.resolution}) {
      for (const double cy : {0.0, m.height * m.resolution}) {
        add(run.scene_from_map.apply(m.origin + Eigen::Vector2d(c * cx - s * cy, s * cx + c * cy)));
      }
    }
  }
  for (const Eigen::Vector2d& p : run.reference) add(p);
  if (!lo.allFinite()) lo = hi = Eigen::Vector2d::Zero();
}

// The map cell under a scene point; false outside the map.
bool map_cell(const RunArtifacts& run, const Rigid2& map_from_scene, const Eigen::Vector2d& p,
              int& x, int& y_from_bottom) {
  const OccupancyMap& m = run.map;
  const Eigen::Vector2d q = map_from_scene.apply(p) - m.origin;
  const double c = std::cos(-m.origin_yaw), s = std::sin(-m.origin_yaw);
  const Eigen::Vector2d local(c * q.x() - s * q.y(), s * q.x() + c * q.y());
  x = static_cast<int>(std::floor(local.x() / m.resolution));
  y_from_bottom = static_cast<int>(std::floor(local.y() / m.resolution));
  return x >= 0 && y_from_bottom >= 0 && x < m.width && y_from_bottom < m.height;
}

void draw_map(const RunArtifacts& run, const Plot& plot, image::RgbCanvas& canvas, bool occupied) {
  const Rigid2 map_from_scene = run.scene_from_map.inverse();
  const OccupancyMap& m = run.map;
  for (int row = 0; row < plot.height; ++row) {
    for (int col = 0; col < plot.width; ++col) {
      const Eigen::Vector2d p =
          plot.lower_left + Eigen::Vector2d(col + 0.5, plot.height - row - 0.5) * plot.resolution;
      int x = 0, y = 0;
      if (!map_cell(run, map_from_scene, p, x, y)) continue;
      const bool is_occupied = m.occupied(x, y);
      if (occupied != is_occupied) continue;
      if (is_occupied) {
        const Eigen::Vector2d centre = run.scene_from_map.apply(m.cell_centre(x, y));
        canvas.dot(col, row,
                   near_truth(centre, run.surfaces, run.tolerance_m) ? colour::kOccupied
                                                                     : colour::kPhantom);
      } else {
        const std::uint8_t v = m.pixels[static_cast<std::size_t>(m.height - 1 - y) *
                                            static_cast<std::size_t>(m.width) +
                                        static_cast<std::size_t>(x)];
        canvas.dot(col, row, v == 205 ? colour::kUnknown : colour::kFree);  // map_server's gray
      }
    }
  }
}

// The label beside the object's middle (down and right of it), kept inside the picture (left out
// of a picture narrower than it).
void draw_label(const Plot& plot, image::RgbCanvas& canvas, const FoundObject& o,
                std::optional<double> length_err_m) {
  const std::string text = object_label(o.kind, length_err_m);
  const Eigen::Vector2d mid = plot.pixel(0.5 * (o.a + o.b));
  const long w = image::text_width(text, kLabelScale), h = image::text_height(kLabelScale);
  const long pad = kLabelScale;                                       // the white box's border
  if (w + 2 * pad > plot.width || h + 2 * pad > plot.height) return;  // no room for it at all
  const long col = std::clamp(std::lround(std::floor(mid.x())) + 3 * pad, pad,
                              std::max(pad, static_cast<long>(plot.width) - w - pad));
  const long row = std::clamp(std::lround(std::floor(mid.y())) + 3 * pad, pad,
                              std::max(pad, static_cast<long>(plot.height) - h - pad));
  image::draw_text(canvas, col, row, text, found_colour(o.kind), kLabelScale,
                   colour::kLabelBackground);
}

void draw_path(const Plot& plot, image::RgbCanvas& canvas, std::span<const Eigen::Vector2d> path,
               Rgb c) {
  for (std::size_t i = 1; i < path.size(); ++i) {
    canvas.line(plot.pixel(path[i - 1]), plot.pixel(path[i]), c, 1);
  }
}

}  // namespace

Eigen::Vector2d Plot::pixel(const Eigen::Vector2d& scene) const {
  const Eigen::Vector2d d = (scene - lower_left) / resolution;
  return {d.x(), static_cast<double>(height) - d.y()};
}

Plot plot_run(const RunArtifacts& run) {
  Plot plot;
  plot.resolution = run.map.resolution > 0.0 ? run.map.resolution : 0.05;
  Eigen::Vector2d lo, hi;
  extent(run, lo, hi);
  constexpr double kMargin = 0.5;  // m
  plot.lower_left = lo - Eigen::Vector2d::Constant(kMargin);
  const Eigen::Vector2d size = (hi - lo + Eigen::Vector2d::Constant(2 * kMargin)) / plot.resolution;
  plot.width = static_cast<int>(std::ceil(size.x() - 1e-9));  // 60.000000001 is 60
  plot.height = static_cast<int>(std::ceil(size.y() - 1e-9));
  plot.rgb.assign(static_cast<std::size_t>(plot.width) * static_cast<std::size_t>(plot.height) * 3,
                  colour::kUnknown.r);
  image::RgbCanvas canvas(plot.width, plot.height, plot.rgb);

  draw_map(run, plot, canvas, false);  // free and unknown space
  for (const TruthSegment& s : run.surfaces) {
    canvas.line(plot.pixel(s.a), plot.pixel(s.b), truth_colour(s.category), 1);
  }
  draw_map(run, plot, canvas, true);  // occupied cells over the truth: phantoms show in red
  for (const UnmappedPart& u : run.unmapped) {
    canvas.line(plot.pixel(u.a), plot.pixel(u.b), colour::kUnmapped, 2);
  }
  for (const FoundObject& o : run.found) {
    canvas.line(plot.pixel(o.a), plot.pixel(o.b), found_colour(o.kind), 2);
  }
  draw_path(plot, canvas, run.reference, colour::kTruePath);
  draw_path(plot, canvas, run.estimated, colour::kEstimatedPath);
  for (std::size_t i = 0; i < run.found.size(); ++i) {  // on top: text must stay legible
    draw_label(plot, canvas, run.found[i],
               i < run.found_length_err_m.size() ? run.found_length_err_m[i] : std::nullopt);
  }
  return plot;
}

std::string object_label(const std::string& kind, std::optional<double> length_err_m) {
  if (!length_err_m) return kind;
  const long cm = std::lround(*length_err_m * 100.0);
  return kind + " " + (cm > 0 ? "+" : "") + std::to_string(cm) + " cm";
}

}  // namespace refmap::eval
