#include "slam/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace refmap::slam {

namespace {

// Ray parameter (m) at which the ray from g (grid coordinates) along dir leaves the partition
// that contains cell (ix, iy).
float tile_exit(const TsdGrid& grid, const Eigen::Vector2f& g, const Eigen::Vector2f& dir, int ix,
                int iy) {
  const int ts = grid.tile_side();
  const float lo_x = static_cast<float>(grid.tile_of(ix) * ts);
  const float lo_y = static_cast<float>(grid.tile_of(iy) * ts);
  float t = std::numeric_limits<float>::infinity();
  if (dir.x() > 0.0f) t = std::min(t, (lo_x + static_cast<float>(ts) - g.x()) / dir.x());
  if (dir.x() < 0.0f) t = std::min(t, (lo_x - g.x()) / dir.x());
  if (dir.y() > 0.0f) t = std::min(t, (lo_y + static_cast<float>(ts) - g.y()) / dir.y());
  if (dir.y() < 0.0f) t = std::min(t, (lo_y - g.y()) / dir.y());
  return std::max(t, 0.0f) * grid.cell_size();
}

// Zero of the bilinear field between ray parameters a (positive side) and b, by regula falsi;
// the nearest-cell values fa, fb stand in where the bilinear field is not defined.
float refine_crossing(const TsdGrid& grid, const Eigen::Vector2f& o, const Eigen::Vector2f& dir,
                      float a, float fa, float b, float fb) {
  if (const auto v = grid.interpolate(o + a * dir); v && *v > 0.0f) fa = *v;
  if (const auto v = grid.interpolate(o + b * dir); v && *v <= 0.0f) fb = *v;
  for (int k = 0; k < 3; ++k) {
    const float t = a + (b - a) * fa / (fa - fb);
    const auto v = grid.interpolate(o + t * dir);
    if (!v) return t;
    if (*v > 0.0f) {
      a = t;
      fa = *v;
    } else {
      b = t;
      fb = *v;
    }
    if (b - a < 1e-4f) break;
  }
  return a + (b - a) * fa / (fa - fb);
}

}  // namespace

void raycast(const TsdGrid& grid, const Pose2& world_from_sensor, const BeamGeometry& beams,
             const RaycastOptions& options, Model& model) {
  model.clear();
  const Eigen::Vector2f o = world_from_sensor * Eigen::Vector2f::Zero();
  const Eigen::Vector2f g0 = grid.to_grid(o);
  const float cell = grid.cell_size();
  const float free_step = options.free_step_factor * grid.truncation();
  const float t_start = std::max(options.min_range, 0.5f * cell);
  const float min_spacing2 = options.min_point_spacing * options.min_point_spacing;
  for (int i = 0, next = 1; i < beams.count; i += next) {
    next = 1;
    const double a = world_from_sensor.yaw + static_cast<double>(beams.angle(i));
    const Eigen::Vector2f dir(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)));
    float prev = std::numeric_limits<float>::quiet_NaN();
    float prev_t = 0.0f;
    float t = t_start;
    while (t <= beams.max_range) {
      const Eigen::Vector2f g = g0 + (t / cell) * dir;
      const int ix = floor_to_int((g.x()));
      const int iy = floor_to_int((g.y()));
      const TsdCell* c = grid.cell(ix, iy);
      if (c == nullptr) {  // partition never touched: unknown throughout, skip it whole
        t = std::max(t + cell, tile_exit(grid, g, dir, ix, iy) + 0.05f * cell);
        prev = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      if (c->weight <= 0.0f) {
        prev = std::numeric_limits<float>::quiet_NaN();
        t += cell;
        continue;
      }
      const float tsd = c->tsd;
      if (tsd <= 0.0f && prev > 0.0f) {  // Algorithm 4, line 8
        const float t_hit = refine_crossing(grid, o, dir, prev_t, prev, t, tsd);
        const Eigen::Vector2f p = o + t_hit * dir;
        const bool too_close =
            !model.points.empty() && (p - model.points.back()).squaredNorm() < min_spacing2;
        if (const auto n = too_close ? std::nullopt : grid.normal(p); n && n->dot(dir) < 0.0f) {
          model.points.push_back(p);
          model.normals.push_back(*n);
          model.beams.push_back(i);
          // The rays up to min_point_spacing beside this hit would only be dropped as too close.
          const float lateral = t_hit * beams.angle_increment;
          if (lateral > 0.0f && options.min_point_spacing > lateral) {
            next = static_cast<int>(std::ceil(options.min_point_spacing / lateral));
          }
        }
        break;
      }
      prev = tsd;
      prev_t = t;
      t += tsd > 0.0f ? std::max(cell, tsd * free_step) : cell;
    }
  }
}

}  // namespace refmap::slam
