// Constructed sweeps with known answers for the 3D Pre-Filter's tests and benchmark: a spun
// UTM-30LX-EW (1081 beams over 270 deg, lines spread over a half turn about the world's x axis
// through the sensor) in a scene of planar rectangles, traced analytically with the physics of
// notes/physics.md: a mirror folds the beam (the echo lies along the original beam at the total
// path), glass lets it through, both may return a surface echo; intensity ~ reflectance *
// cos(incidence) / path^2, a mirror's surface echo ~2.5x white paper, a pane's weak. Every echo
// carries the truth of what it came from.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "pipeline/sweep/sweep_assembler.hpp"

namespace refmap::test3d {

enum class Material : std::uint8_t { kDiffuse, kMirror, kGlass, kBody };
enum class Truth : std::uint8_t { kNone, kReal, kMirrorSurface, kGlassSurface, kMirrored, kBehindGlass, kBody };

struct Rect {
  Eigen::Vector3d centre, u, v;  // u, v orthonormal
  double half_u = 0.0, half_v = 0.0;
  Material material = Material::kDiffuse;
  double reflectance = 0.7;         // diffuse albedo (mirror: its reflectance)
  double surface_echo_share = 0.0;  // mirror / glass: share of beams that echo on the surface

  Eigen::Vector3d normal() const { return u.cross(v); }
  std::array<Eigen::Vector3d, 4> corners() const {
    return {centre - half_u * u - half_v * v, centre + half_u * u - half_v * v,
            centre + half_u * u + half_v * v, centre - half_u * u + half_v * v};
  }
};

struct Scene {
  std::vector<Rect> rects;
  Eigen::Vector3d sensor{0.0, 0.0, 1.0};
  double range_sigma_m = 0.003;
  double intensity_at_1m = 20000.0;  // white paper, perpendicular, 1 m
  std::uint64_t seed = 7;
  int lines = 120;
  int beams = 1081;

  // An axis-aligned box seen from inside: six walls with their own reflectance
  // (x-, x+, y-, y+, floor, ceiling).
  void add_room(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::array<double, 6> rho) {
    const Eigen::Vector3d c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
    rects.push_back({{lo.x(), c.y(), c.z()}, Y, Z, h.y(), h.z(), Material::kDiffuse, rho[0]});
    rects.push_back({{hi.x(), c.y(), c.z()}, Y, Z, h.y(), h.z(), Material::kDiffuse, rho[1]});
    rects.push_back({{c.x(), lo.y(), c.z()}, X, Z, h.x(), h.z(), Material::kDiffuse, rho[2]});
    rects.push_back({{c.x(), hi.y(), c.z()}, X, Z, h.x(), h.z(), Material::kDiffuse, rho[3]});
    rects.push_back({{c.x(), c.y(), lo.z()}, X, Y, h.x(), h.y(), Material::kDiffuse, rho[4]});
    rects.push_back({{c.x(), c.y(), hi.z()}, X, Y, h.x(), h.y(), Material::kDiffuse, rho[5]});
  }
  // A closed axis-aligned box seen from outside (furniture, the robot's body).
  void add_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Material material, double rho) {
    const Eigen::Vector3d c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
    for (const double s : {-1.0, 1.0}) {
      rects.push_back({c + s * h.x() * X, Y, Z, h.y(), h.z(), material, rho});
      rects.push_back({c + s * h.y() * Y, X, Z, h.x(), h.z(), material, rho});
      rects.push_back({c + s * h.z() * Z, X, Y, h.x(), h.y(), material, rho});
    }
  }
};

// Beam direction of (line, beam): the scan plane (x forward, y left) turned about x by the rig
// angle of the line.
inline Eigen::Vector3d beam_direction(const Scene& scene, int line, int beam) {
  const double a = (-135.0 + 0.25 * beam) * std::numbers::pi / 180.0;
  const double theta = std::numbers::pi * (line + 0.5) / scene.lines;
  return {std::cos(a), std::sin(a) * std::cos(theta), std::sin(a) * std::sin(theta)};
}

// SplitMix64: deterministic per (seed, key) on every platform.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
inline double uniform(std::uint64_t key) { return static_cast<double>(mix(key) >> 11) * 0x1.0p-53; }
inline double gaussian(std::uint64_t key) {  // Box-Muller
  const double u1 = std::max(uniform(key), 1e-300), u2 = uniform(key ^ 0xA5A5A5A5ULL);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

struct TracedEcho {
  double range = 0.0, intensity = 0.0;
  Truth truth = Truth::kNone;
};

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  int rect = -1;
};

inline Hit nearest_hit(const Scene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& d, int skip) {
  Hit best;
  for (int i = 0; i < static_cast<int>(scene.rects.size()); ++i) {
    if (i == skip) continue;
    const Rect& r = scene.rects[static_cast<std::size_t>(i)];
    const Eigen::Vector3d n = r.normal();
    const double dn = d.dot(n);
    if (std::abs(dn) < 1e-12) continue;
    const double t = (r.centre - o).dot(n) / dn;
    if (t <= 1e-9 || t >= best.t) continue;
    const Eigen::Vector3d q = o + t * d - r.centre;
    if (std::abs(q.dot(r.u)) <= r.half_u && std::abs(q.dot(r.v)) <= r.half_v) best = {t, i};
  }
  return best;
}

// The echoes of one beam, nearest first (at most 3).
inline std::vector<TracedEcho> trace(const Scene& scene, int line, int beam) {
  std::vector<TracedEcho> echoes;
  Eigen::Vector3d o = scene.sensor, d = beam_direction(scene, line, beam);
  double path = 0.0, factor = 1.0;
  bool mirrored = false, through_glass = false;
  int skip = -1;
  const std::uint64_t key = scene.seed * 0x100000000ULL + static_cast<std::uint64_t>(line) * 4096u +
                            static_cast<std::uint64_t>(beam);
  for (int segment = 0; segment < 4; ++segment) {
    const Hit hit = nearest_hit(scene, o, d, skip);
    if (hit.rect < 0) break;
    const Rect& r = scene.rects[static_cast<std::size_t>(hit.rect)];
    path += hit.t;
    const double cosine = std::abs(d.dot(r.normal()));
    const double fall_off = scene.intensity_at_1m / (path * path);
    const Eigen::Vector3d q = o + hit.t * d;
    if (r.material == Material::kMirror || r.material == Material::kGlass) {
      const bool mirror = r.material == Material::kMirror;
      if (!mirrored && !through_glass &&
          uniform(key * 31u + static_cast<std::uint64_t>(hit.rect)) < r.surface_echo_share) {
        echoes.push_back({path, fall_off * (mirror ? 2.5 : 0.1),
                          mirror ? Truth::kMirrorSurface : Truth::kGlassSurface});
      }
      if (mirror) {
        d = d - 2.0 * d.dot(r.normal()) * r.normal();
        factor *= r.reflectance;
        mirrored = true;
      } else {
        factor *= 0.92;  // two surfaces' transmission
        through_glass = true;
      }
      o = q;
      skip = hit.rect;
      continue;
    }
    const Truth truth = r.material == Material::kBody ? Truth::kBody
                        : mirrored                    ? Truth::kMirrored
                        : through_glass               ? Truth::kBehindGlass
                                                      : Truth::kReal;
    echoes.push_back({path, factor * fall_off * r.reflectance * cosine, truth});
    break;
  }
  for (std::size_t e = 0; e < echoes.size(); ++e) {
    echoes[e].range += scene.range_sigma_m * gaussian(key * 7u + e);
  }
  std::sort(echoes.begin(), echoes.end(), [](const auto& a, const auto& b) { return a.range < b.range; });
  if (echoes.size() > 3) echoes.resize(3);
  return echoes;
}

struct ConstructedSweep {
  pipeline::sweep::Sweep sweep;
  std::vector<Truth> truth;  // per slot
};

inline ConstructedSweep render(const Scene& scene) {
  ConstructedSweep out;
  pipeline::sweep::Sweep& s = out.sweep;
  s.lines = scene.lines;
  s.beams = scene.beams;
  s.origin = scene.sensor;
  s.start_ns = 0;
  s.end_ns = static_cast<std::int64_t>(scene.lines) * 25'000'000;
  s.end_angle = std::numbers::pi;
  const std::size_t slots = static_cast<std::size_t>(scene.lines) * static_cast<std::size_t>(scene.beams) * 3u;
  pipeline::sweep::SweepPoint empty;
  empty.x = empty.y = empty.z = std::numeric_limits<float>::quiet_NaN();
  s.points.assign(slots, empty);
  out.truth.assign(slots, Truth::kNone);
  for (int line = 0; line < scene.lines; ++line) {
    for (int beam = 0; beam < scene.beams; ++beam) {
      const Eigen::Vector3d d = beam_direction(scene, line, beam);
      const auto echoes = trace(scene, line, beam);
      for (std::size_t e = 0; e < echoes.size(); ++e) {
        const std::size_t slot =
            (static_cast<std::size_t>(line) * static_cast<std::size_t>(scene.beams) + static_cast<std::size_t>(beam)) * 3u + e;
        pipeline::sweep::SweepPoint& p = s.points[slot];
        const Eigen::Vector3d world = scene.sensor + echoes[e].range * d;
        p.x = static_cast<float>(world.x());
        p.y = static_cast<float>(world.y());
        p.z = static_cast<float>(world.z());
        p.range = static_cast<float>(echoes[e].range);
        p.intensity = static_cast<float>(echoes[e].intensity);
        p.echo = static_cast<std::uint8_t>(e);
        p.line = static_cast<std::uint16_t>(line);
        p.beam = static_cast<std::uint16_t>(beam);
        p.time_ns = static_cast<std::int64_t>(line) * 25'000'000 + static_cast<std::int64_t>(beam) * 17'361;
        out.truth[slot] = echoes[e].truth;
        ++s.valid_points;
      }
    }
  }
  return out;
}

// The scenes of the tests. A box room 5 x 4.4 x 2.4 m; the sensor 1 m above the floor on a
// robot whose body is a 0.5 x 0.4 x 0.28 m box below it.
inline Scene room_scene() {
  Scene scene;
  scene.add_room({-2.0, -2.2, 0.0}, {3.0, 2.2, 2.4}, {0.8, 0.6, 0.5, 0.45, 0.3, 0.7});
  scene.add_box({-0.25, -0.2, 0.0}, {0.25, 0.2, 0.28}, Material::kBody, 0.4);
  return scene;
}

// The 60 x 40 cm mirror, 2 m in front, turned 20 deg about the vertical so that it shows the
// left part of the room (a dark cabinet and a white board against the left wall), which the
// sensor also sees directly.
inline Rect mirror_60x40() {
  const double phi = 20.0 * std::numbers::pi / 180.0;
  // normal (-cos phi, sin phi, 0) = u x v faces the sensor
  return {{2.0, 0.0, 1.0}, {-std::sin(phi), -std::cos(phi), 0.0}, {0.0, 0.0, 1.0}, 0.3, 0.2,
          Material::kMirror, 0.9, 0.6};
}

inline Scene mirror_scene() {
  Scene scene = room_scene();
  scene.rects.push_back(mirror_60x40());
  scene.add_box({-1.0, 1.75, 0.0}, {-0.55, 2.2, 0.95}, Material::kDiffuse, 0.15);   // cabinet
  scene.rects.push_back({{-0.25, 2.19, 1.3}, {1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, 0.3, 0.35,
                         Material::kDiffuse, 1.0});  // white board on the left wall
  return scene;
}

// An 80 x 100 cm pane 1.5 m in front, the room's far wall 0.5 m behind it.
inline Rect glass_80x100() {
  return {{1.5, 0.0, 1.0}, {0.0, -1.0, 0.0}, {0.0, 0.0, 1.0}, 0.4, 0.5, Material::kGlass, 0.0, 0.8};
}

inline Scene glass_scene() {
  Scene scene;
  scene.add_room({-2.0, -2.2, 0.0}, {2.0, 2.2, 2.4}, {0.8, 0.6, 0.5, 0.9, 0.3, 0.7});
  scene.add_box({-0.25, -0.2, 0.0}, {0.25, 0.2, 0.28}, Material::kBody, 0.4);
  scene.rects.push_back(glass_80x100());
  return scene;
}

}  // namespace refmap::test3d
