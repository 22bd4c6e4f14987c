// The physics of one beam, shared by the 2D and the 3D ray tracer (docs/scene-format.md,
// "Physics rules of the ray tracer", rules 2-10): the reflection model of thesis eq. 7.4/7.5 with
// mirror, metal and glass, the robot's own body seen via a reflector, jumping edges, noise,
// merging, range limits and SCIP error codes. Only the geometry differs between 2D and 3D: it
// comes from a `World` (segments on a grid, or polygons in a BVH) with
//
//   using Point = Vec2 | Vec3;                 // direction and position type
//   struct Ray { Point origin, direction; };   // plus whatever footprint_edges needs
//   std::optional<SurfaceHit> first_hit(Point o, Point d, double t_max, std::uint32_t skip) const;
//   Surface surface(std::uint32_t index) const;           // normal, material, object
//   Point reflect(Point d, Point normal) const;            // the direction after a mirror
//   bool continuous(std::uint32_t a, std::uint32_t b) const;  // one surface (rule 5)
//   std::pair<Point, Point> footprint_edges(const Ray& ray, double half_angle) const;
//   static constexpr std::uint32_t kNone;                  // "skip nothing"
//
// Everything here is allocation free and runs on the caller's stack.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "tools/sim/echo.hpp"
#include "tools/sim/rng.hpp"
#include "tools/sim/scene.hpp"

namespace refmap::sim {

// Per-material constants the tracers precompute from the scene's materials.
struct MaterialTerms {
  double cos_window = 0.0;  // cos(echo_window_deg)
  double noise_var = 0.0;   // intensity_noise^2
};
std::vector<MaterialTerms> material_terms(const std::vector<Material>& materials);

// The label of a direct echo from a surface of this kind.
EchoLabel surface_label(MaterialKind kind);

// The noise of a beam comes from its own generator keyed by (seed, scan start in whole
// microseconds, step): a beam does not depend on rendering order or on the requested steps.
inline Rng beam_rng(std::uint64_t seed, double scan_start_time_s, int step) {
  const auto time_key = std::bit_cast<std::uint64_t>(std::llround(scan_start_time_s * 1e6));
  return Rng(mix64(seed ^ mix64(time_key ^ mix64(static_cast<std::uint64_t>(step)))));
}

// The steps a render covers; std::out_of_range outside [AMIN, AMAX] or first > last.
std::pair<int, int> resolve_steps(const ScannerConfig& sc, const ScanOptions& options);
// std::out_of_range naming `what` for a step outside [AMIN, AMAX].
void check_step(const ScannerConfig& sc, int step, const char* what);

// Fills the scan's common header (steps, times, poses) and sizes its beams (a no-op once warm).
template <class Scan, class PoseAt>
void begin_scan(const ScannerConfig& sc, double scan_start_time_s, const ScanOptions& options,
                const PoseAt& pose_at, Scan& out) {
  const auto [first, last] = resolve_steps(sc, options);
  out.start_time_s = scan_start_time_s;
  out.first_step = first;
  out.last_step = last;
  out.start_pose = pose_at(scan_start_time_s);
  out.end_time_s = scan_start_time_s + sc.step_time(last);
  out.end_pose = pose_at(out.end_time_s);
  out.beams.resize(static_cast<std::size_t>(last - first + 1));
}

// The nearest surface along a ray.
struct SurfaceHit {
  double t = 0.0;           // m along the unit direction
  std::uint32_t index = 0;  // the World's surface index
};

template <class Point>
struct Surface {
  Point normal;                // unit
  std::uint32_t material = 0;  // index into the scene's materials
  std::uint32_t object = 0;    // index into the scene's objects
};

// Ray o + t d (d unit) entering the ball (c, r) from outside (a disc in 2D, a sphere in 3D): the
// entry t, or nothing.
template <class Point>
std::optional<double> enter_ball(Point o, Point d, Point c, double r) {
  const Point oc = o - c;
  const double b = dot(oc, d);
  const double q = dot(oc, oc) - r * r;
  if (q <= 0.0 || b >= 0.0) return std::nullopt;  // starts inside, or moves away
  const double disc = b * b - q;
  if (disc < 0.0) return std::nullopt;
  return -b - std::sqrt(disc);
}

// A return before merging, noise and range limits.
template <class Point>
struct Candidate {
  double range_m = 0.0;
  double intensity = 0.0;
  double noise_var = 0.0;  // variance of the multiplicative intensity noise
  EchoLabel label = EchoLabel::real_surface;
  std::uint32_t object = kNoObject;
  Point point;
};

// Fixed capacity: the tracer stops adding once full (allocation free).
template <class Point>
struct CandidateList {
  static constexpr int kCapacity = 12;
  std::array<Candidate<Point>, kCapacity> items{};
  int size = 0;
  void add(const Candidate<Point>& c) {
    if (size < kCapacity) items[static_cast<std::size_t>(size++)] = c;
  }
};

// Rule 8: sort by range (stable insertion sort of a handful of items: the same order on every
// standard library) and merge returns closer than the separation. Returns the count left.
template <class Point>
int sort_and_merge(CandidateList<Point>& cands, double separation_m) {
  auto& it = cands.items;
  for (int i = 1; i < cands.size; ++i)
    for (auto k = static_cast<std::size_t>(i); k > 0 && it[k].range_m < it[k - 1].range_m; --k)
      std::swap(it[k], it[k - 1]);
  int merged = 0;
  for (int i = 0; i < cands.size; ++i) {
    const Candidate<Point> c = it[static_cast<std::size_t>(i)];
    if (merged > 0) {
      Candidate<Point>& prev = it[static_cast<std::size_t>(merged - 1)];
      if (c.range_m - prev.range_m < separation_m) {
        const double w = prev.intensity + c.intensity;
        if (w > 0.0) prev.range_m = (prev.range_m * prev.intensity + c.range_m * c.intensity) / w;
        if (c.intensity > prev.intensity) {  // the stronger return names the merged echo
          prev.label = c.label;
          prev.object = c.object;
          prev.point = c.point;
        }
        prev.intensity = w;
        continue;
      }
    }
    it[static_cast<std::size_t>(merged++)] = c;
  }
  return merged;
}

// Rules 9-10: range limits, SCIP error codes, mm and 18-bit intensities.
template <class Point>
void report(const ScannerConfig& sc, const CandidateList<Point>& cands, int count,
            BasicRenderedBeam<Point>& out) {
  out.echo_count = 0;
  out.error = kErrorNone;
  bool too_near = false;
  for (int i = 0; i < count && out.echo_count < sc.max_echoes; ++i) {
    const Candidate<Point>& c = cands.items[static_cast<std::size_t>(i)];
    if (c.range_m < sc.min_range_m) {
      too_near = true;
      continue;
    }
    if (c.range_m > sc.max_range_m) break;
    BasicEcho<Point>& e = out.echoes[out.echo_count++];
    e.range_mm = static_cast<std::uint32_t>(std::llround(c.range_m * 1000.0));
    e.intensity = static_cast<std::uint32_t>(
        std::min<double>(kMaxIntensity, std::max(0.0, std::round(c.intensity))));
    e.label = c.label;
    e.object = c.object;
    e.true_point = c.point;
  }
  if (out.echo_count == 0) out.error = too_near ? kErrorTooNear : kErrorNoObject;
}

// One beam's work, in the order of the physics rules.
template <class World>
class BeamTracer {
 public:
  using Point = typename World::Point;
  using Ray = typename World::Ray;
  using Candidates = CandidateList<Point>;

  BeamTracer(const World& world, const ScannerConfig& scanner, bool noise,
             const std::vector<Material>& materials, std::span<const MaterialTerms> terms,
             Rng& rng)
      : world_(world), sc_(scanner), noise_(noise), materials_(materials), terms_(terms),
        rng_(rng) {}

  // Rules 2-10 for one beam.
  void render(const Ray& ray, BasicRenderedBeam<Point>& out) const {
    Candidates cands;
    trace(ray.origin, ray.direction, cands);
    mix_jumping_edge(ray, cands);
    add_noise(cands);
    report(sc_, cands, sort_and_merge(cands, sc_.echo_separation_m), out);
  }

  // Rules 2-4: follow the beam, reflecting at mirror/metal, passing glass, stopping at diffuse.
  void trace(Point origin, Point dir, Candidates& cands) const {
    Point o = origin;
    Point d = dir;
    double path = 0.0;      // m along the folded path
    double gain = 1.0;      // round-trip power factor of the path so far
    double path_var = 0.0;  // intensity-noise variance picked up from reflectors on the path
    bool mirrored = false;
    bool behind_glass = false;
    int bounces = 0;
    std::uint32_t skip = World::kNone;
    for (int crossings = 0; crossings < Candidates::kCapacity; ++crossings) {
      const double t_max = sc_.max_range_m + sc_.echo_separation_m - path;
      if (t_max <= 0.0) return;
      const std::optional<SurfaceHit> hit = world_.first_hit(o, d, t_max, skip);
      if (mirrored && sc_.self_radius_m > 0.0) {  // back at the robot itself
        const auto t_self = enter_ball(o, d, origin, sc_.self_radius_m);
        if (t_self && *t_self <= t_max && (!hit || *t_self < hit->t)) {
          const Point p = o + *t_self * d;
          const double cos_a = std::abs(dot(d, (1.0 / sc_.self_radius_m) * (p - origin)));
          add(cands, path + *t_self, gain * sc_.self_albedo * std::sqrt(cos_a), path_var,
              EchoLabel::mirrored_phantom, kSelfObject, p);
          return;
        }
      }
      if (!hit) return;
      const Surface<Point> surface = world_.surface(hit->index);
      const Material& mat = materials_[surface.material];
      const MaterialTerms& terms = terms_[surface.material];
      const double range = path + hit->t;
      const Point p = o + hit->t * d;
      // alpha: the angle between the beam and the surface normal.
      const double cos_a = std::min(1.0, std::abs(dot(d, surface.normal)));
      const EchoLabel label = mirrored       ? EchoLabel::mirrored_phantom
                              : behind_glass ? EchoLabel::through_glass
                                             : surface_label(mat.kind);
      // Thesis eq. 7.4: k * cos^n(alpha); add() applies eq. 7.5 (1/d^2).
      const double k_cos = gain * mat.peak * std::pow(cos_a, mat.exponent);
      if (mat.kind == MaterialKind::diffuse) {
        add(cands, range, k_cos, path_var + terms.noise_var, label, surface.object, p);
        return;
      }
      // Specular kinds echo from their surface only near normal incidence.
      if (cos_a >= terms.cos_window && chance(mat.echo_probability))
        add(cands, range, k_cos, path_var + terms.noise_var, label, surface.object, p);
      if (mat.kind == MaterialKind::glass) {
        gain *= mat.transmittance * mat.transmittance;
        behind_glass = true;
      } else {
        if (++bounces > sc_.max_bounces) return;
        gain *= mat.reflectance * mat.reflectance;
        path_var += terms.noise_var;
        d = world_.reflect(d, surface.normal);
        mirrored = true;
      }
      if (gain <= 0.0) return;
      o = p;
      path = range;
      skip = hit->index;
    }
  }

  // Rule 5: the footprint straddles a depth step between two diffuse surfaces.
  void mix_jumping_edge(const Ray& ray, Candidates& cands) const {
    if (!noise_ || sc_.beam_divergence_deg <= 0.0 || sc_.mixed_probability <= 0.0 ||
        cands.size == 0 || cands.items[0].label != EchoLabel::real_surface)
      return;
    const double half = 0.5 * deg_to_rad(sc_.beam_divergence_deg);
    const auto [left_dir, right_dir] = world_.footprint_edges(ray, half);
    const auto left = world_.first_hit(ray.origin, left_dir, sc_.max_range_m, World::kNone);
    const auto right = world_.first_hit(ray.origin, right_dir, sc_.max_range_m, World::kNone);
    if (!left || !right || world_.continuous(left->index, right->index)) return;
    if (materials_[world_.surface(left->index).material].kind != MaterialKind::diffuse ||
        materials_[world_.surface(right->index).material].kind != MaterialKind::diffuse)
      return;
    if (std::abs(left->t - right->t) <= sc_.echo_separation_m || !chance(sc_.mixed_probability))
      return;
    const double near = std::min(left->t, right->t);
    const double far = std::max(left->t, right->t);
    Candidate<Point>& c = cands.items[0];  // the nearest: tracing adds in range order
    c.range_m = near + rng_.uniform() * (far - near);
    c.label = EchoLabel::mixed_edge;
    c.point = ray.origin + c.range_m * ray.direction;
  }

  // Rule 6: Gaussian range noise, multiplicative intensity noise.
  void add_noise(Candidates& cands) const {
    if (!noise_) return;
    for (int i = 0; i < cands.size; ++i) {
      Candidate<Point>& c = cands.items[static_cast<std::size_t>(i)];
      c.range_m += sc_.range_noise_m * rng_.normal();
      const double sigma = std::sqrt(sc_.intensity_noise * sc_.intensity_noise + c.noise_var);
      c.intensity *= std::max(0.0, 1.0 + sigma * rng_.normal());
    }
  }

 private:
  bool chance(double p) const { return noise_ ? rng_.uniform() < p : p > 0.0; }

  // Rule 7 (detection) and the range fall-off: I ~ L^-p over the total path L (p fitted to the
  // real sensor, docs/simulator.md; eq. 7.5's inverse square is p = 2). The intensity scale
  // changes the reported units only, not what is detected.
  void add(Candidates& cands, double range, double k_cos, double noise_var, EchoLabel label,
           std::uint32_t object, Point p) const {
    const double intensity = sc_.reference_intensity * k_cos * sc_.range_falloff(range);
    if (intensity >= sc_.min_intensity)
      cands.add({range, intensity * sc_.intensity_scale, noise_var, label, object, p});
  }

  const World& world_;
  const ScannerConfig& sc_;
  bool noise_;
  const std::vector<Material>& materials_;
  std::span<const MaterialTerms> terms_;
  Rng& rng_;
};

}  // namespace refmap::sim
