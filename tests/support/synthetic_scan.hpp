// Tiny ray-cast worlds for the Pre-Filter tests and benchmark: straight walls (one echo) and
// mirrors (an echo from the mirror surface, then one from where the reflected beam lands,
// reported at the total path length along the original beam). Sensor at the origin, UTM-30LX-EW
// geometry (1081 beams, 0.25 degree steps, 270 degrees).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <vector>

#include "pipeline/laser_scan.hpp"

namespace refmap::pipeline::testing {

inline constexpr float kDegree = 0.017453292519943295f;
inline constexpr float kUtmAngleMin = -135.0f * kDegree;
inline constexpr float kUtmIncrement = 0.25f * kDegree;

struct Surface {
  Eigen::Vector2f a, b;
  bool mirror = false;
  float intensity = 3000.0f;
};

struct World {
  std::vector<Surface> surfaces;

  void wall(Eigen::Vector2f a, Eigen::Vector2f b) { surfaces.push_back({a, b, false, 3000.0f}); }
  void mirror(Eigen::Vector2f a, Eigen::Vector2f b) { surfaces.push_back({a, b, true, 8000.0f}); }
  // Walls of the box [x0, x1] x [y0, y1].
  void room(float x0, float x1, float y0, float y1) {
    wall({x0, y0}, {x1, y0});
    wall({x1, y0}, {x1, y1});
    wall({x1, y1}, {x0, y1});
    wall({x0, y1}, {x0, y0});
  }
};

struct Hit {
  float t = 0.0f;
  const Surface* surface = nullptr;
};

// Nearest surface hit by origin + t * direction, t > t_min; mirrors ignored on request.
inline std::optional<Hit> cast(const World& world, const Eigen::Vector2f& origin,
                               const Eigen::Vector2f& direction, bool with_mirrors) {
  std::optional<Hit> best;
  for (const Surface& s : world.surfaces) {
    if (s.mirror && !with_mirrors) continue;
    const Eigen::Vector2f e = s.b - s.a;
    const float denom = direction.x() * e.y() - direction.y() * e.x();
    if (std::abs(denom) < 1e-9f) continue;
    const Eigen::Vector2f w = s.a - origin;
    const float t = (w.x() * e.y() - w.y() * e.x()) / denom;
    const float u = (w.x() * direction.y() - w.y() * direction.x()) / denom;
    if (t <= 1e-4f || u < 0.0f || u > 1.0f) continue;
    if (!best || t < best->t) best = Hit{t, &s};
  }
  return best;
}

inline LaserScan render(const World& world, std::uint64_t sequence = 0) {
  LaserScan scan;
  scan.sequence = sequence;
  scan.angle_min_rad = kUtmAngleMin;
  scan.angle_increment_rad = kUtmIncrement;
  scan.beam_count = kMaxBeams;
  for (int i = 0; i < kMaxBeams; ++i) {
    const auto beam = static_cast<std::size_t>(i);
    const float angle = scan.beam_angle(i);
    const Eigen::Vector2f direction(std::cos(angle), std::sin(angle));
    const auto hit = cast(world, Eigen::Vector2f::Zero(), direction, true);
    scan.echo_count[beam] = 0;
    if (!hit) continue;
    scan.echoes[beam][0] = EchoReturn{hit->t, hit->surface->intensity};
    scan.echo_count[beam] = 1;
    if (!hit->surface->mirror) continue;
    const Eigen::Vector2f e = (hit->surface->b - hit->surface->a).normalized();
    const Eigen::Vector2f n(-e.y(), e.x());
    const Eigen::Vector2f reflected = direction - 2.0f * direction.dot(n) * n;
    const auto second = cast(world, hit->t * direction, reflected, false);
    if (!second) continue;
    // What the mirror shows: intensities that vary from beam to beam (notes/physics.md).
    const float shown =
        second->surface->intensity * (1.0f + 0.5f * std::sin(0.7f * static_cast<float>(i)));
    scan.echoes[beam][1] = EchoReturn{hit->t + second->t, shown};
    scan.echo_count[beam] = 2;
  }
  return scan;
}

// The point at range `range_m` on beam `beam` of a UTM scan.
inline Eigen::Vector2f on_beam(int beam, float range_m) {
  const float angle = kUtmAngleMin + static_cast<float>(beam) * kUtmIncrement;
  return range_m * Eigen::Vector2f(std::cos(angle), std::sin(angle));
}

}  // namespace refmap::pipeline::testing
