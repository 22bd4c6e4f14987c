#include "tools/sim/world3d/raytracer3d.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "tools/sim/rng.hpp"

namespace refmap::sim3d {

namespace {

using sim::deg_to_rad;
using sim::Rng;

std::vector<Polygon> scene_polygons(const Scene3d& scene) {
  std::vector<Polygon> out;
  for (std::uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
    const Object3& o = scene.objects[oi];
    for (const auto& face : o.faces)
      out.push_back(make_polygon(face, oi, static_cast<std::uint32_t>(o.material)));
  }
  return out;
}

// A return before merging, noise and range limits (as in 2D, with a 3D point).
struct Candidate {
  double range_m = 0.0;
  double intensity = 0.0;
  double noise_var = 0.0;
  EchoLabel label = EchoLabel::real_surface;
  std::uint32_t object = kNoObject;
  Vec3 point;
};

struct CandidateList {
  static constexpr int kCapacity = 12;
  std::array<Candidate, kCapacity> items{};
  int size = 0;
  void add(const Candidate& c) {
    if (size < kCapacity) items[static_cast<std::size_t>(size++)] = c;
  }
};

EchoLabel surface_label(MaterialKind kind) {
  switch (kind) {
    case MaterialKind::diffuse:
      return EchoLabel::real_surface;
    case MaterialKind::mirror:
      return EchoLabel::mirror_surface;
    case MaterialKind::glass:
      return EchoLabel::glass_surface;
    case MaterialKind::metal:
      return EchoLabel::metal_surface;
  }
  return EchoLabel::real_surface;
}

// Ray o + t d (d unit) entering the sphere (c, r) from outside: the entry t, or nothing.
std::optional<double> enter_sphere(Vec3 o, Vec3 d, Vec3 c, double r) {
  const Vec3 oc = o - c;
  const double b = dot(oc, d);
  const double q = dot(oc, oc) - r * r;
  if (q <= 0.0 || b >= 0.0) return std::nullopt;
  const double disc = b * b - q;
  if (disc < 0.0) return std::nullopt;
  return -b - std::sqrt(disc);
}

// Two hits lie on one continuous surface: the same polygon or neighbours sharing a corner.
bool continuous(const Polygon& p, const Polygon& q) {
  if (&p == &q) return true;
  for (Vec3 u : p.corners)
    for (Vec3 v : q.corners)
      if (norm(u - v) < 1e-9) return true;
  return false;
}

class BeamTracer {
 public:
  BeamTracer(const Scene3d& scene, const PolygonBvh& bvh,
             std::span<const sim::detail::MaterialTerms> terms, Rng& rng)
      : scene_(scene), sc_(scene.scanner), bvh_(bvh), terms_(terms), rng_(rng) {}

  // Rules 2-4 of the 2D physics: reflect at mirror/metal, pass glass, stop at diffuse.
  void trace(Vec3 origin, Vec3 dir, CandidateList& cands) const {
    const auto polys = bvh_.polygons();
    Vec3 o = origin;
    Vec3 d = dir;
    double path = 0.0;
    double gain = 1.0;
    double path_var = 0.0;
    bool mirrored = false;
    bool behind_glass = false;
    int bounces = 0;
    std::uint32_t skip = kNoPolygon;
    for (int crossings = 0; crossings < CandidateList::kCapacity; ++crossings) {
      const double t_max = sc_.max_range_m + sc_.echo_separation_m - path;
      if (t_max <= 0.0) return;
      const auto hit = bvh_.first_hit(o, d, t_max, skip);
      if (mirrored && sc_.self_radius_m > 0.0) {  // back at the rig itself
        const auto t_self = enter_sphere(o, d, origin, sc_.self_radius_m);
        if (t_self && *t_self <= t_max && (!hit || *t_self < hit->t)) {
          const Vec3 p = o + *t_self * d;
          const double cos_a = std::abs(dot(d, (1.0 / sc_.self_radius_m) * (p - origin)));
          add(cands, path + *t_self, gain * sc_.self_albedo * std::sqrt(cos_a), path_var,
              EchoLabel::mirrored_phantom, kSelfObject, p);
          return;
        }
      }
      if (!hit) return;
      const Polygon& poly = polys[hit->polygon];
      const Material& mat = scene_.materials[poly.material];
      const sim::detail::MaterialTerms& terms = terms_[poly.material];
      const double range = path + hit->t;
      const Vec3 p = o + hit->t * d;
      // alpha: the angle between the beam and the surface normal, in 3D.
      const double cos_a = std::min(1.0, std::abs(dot(d, poly.normal)));
      const EchoLabel label = mirrored       ? EchoLabel::mirrored_phantom
                              : behind_glass ? EchoLabel::through_glass
                                             : surface_label(mat.kind);
      const double k_cos = gain * mat.peak * std::pow(cos_a, mat.exponent);  // eq. 7.4
      if (mat.kind == MaterialKind::diffuse) {
        add(cands, range, k_cos, path_var + terms.noise_var, label, poly.object, p);
        return;
      }
      if (cos_a >= terms.cos_window && chance(mat.echo_probability))
        add(cands, range, k_cos, path_var + terms.noise_var, label, poly.object, p);
      if (mat.kind == MaterialKind::glass) {
        gain *= mat.transmittance * mat.transmittance;
        behind_glass = true;
      } else {
        if (++bounces > sc_.max_bounces) return;
        gain *= mat.reflectance * mat.reflectance;
        path_var += terms.noise_var;
        d = normalized(reflect(d, poly.normal));
        mirrored = true;
      }
      if (gain <= 0.0) return;
      o = p;
      path = range;
      skip = hit->polygon;
    }
  }

  // Rule 5: the footprint straddles a depth step; its edges are taken in the scan plane.
  void mix_jumping_edge(const Ray3& ray, CandidateList& cands) const {
    if (!scene_.noise || sc_.beam_divergence_deg <= 0.0 || sc_.mixed_probability <= 0.0 ||
        cands.size == 0 || cands.items[0].label != EchoLabel::real_surface)
      return;
    const auto polys = bvh_.polygons();
    const double half = 0.5 * deg_to_rad(sc_.beam_divergence_deg);
    const double c = std::cos(half);
    const double s = std::sin(half);
    const auto left =
        bvh_.first_hit(ray.origin, c * ray.direction + s * ray.in_plane, sc_.max_range_m);
    const auto right =
        bvh_.first_hit(ray.origin, c * ray.direction - s * ray.in_plane, sc_.max_range_m);
    if (!left || !right || continuous(polys[left->polygon], polys[right->polygon])) return;
    if (scene_.materials[polys[left->polygon].material].kind != MaterialKind::diffuse ||
        scene_.materials[polys[right->polygon].material].kind != MaterialKind::diffuse)
      return;
    if (std::abs(left->t - right->t) <= sc_.echo_separation_m || !chance(sc_.mixed_probability))
      return;
    const double near = std::min(left->t, right->t);
    const double far = std::max(left->t, right->t);
    Candidate& cand = cands.items[0];
    cand.range_m = near + rng_.uniform() * (far - near);
    cand.label = EchoLabel::mixed_edge;
    cand.point = ray.origin + cand.range_m * ray.direction;
  }

  // Rule 6: Gaussian range noise, multiplicative intensity noise.
  void add_noise(CandidateList& cands) const {
    if (!scene_.noise) return;
    for (int i = 0; i < cands.size; ++i) {
      Candidate& c = cands.items[static_cast<std::size_t>(i)];
      c.range_m += sc_.range_noise_m * rng_.normal();
      const double sigma = std::sqrt(sc_.intensity_noise * sc_.intensity_noise + c.noise_var);
      c.intensity *= std::max(0.0, 1.0 + sigma * rng_.normal());
    }
  }

 private:
  bool chance(double p) const { return scene_.noise ? rng_.uniform() < p : p > 0.0; }

  // Rule 7 and eq. 7.5: detection threshold, 1/L^2 over the total path.
  void add(CandidateList& cands, double range, double k_cos, double noise_var, EchoLabel label,
           std::uint32_t object, Vec3 p) const {
    const double intensity = sc_.reference_intensity * k_cos / (range * range);
    if (intensity >= sc_.min_intensity) cands.add({range, intensity, noise_var, label, object, p});
  }

  const Scene3d& scene_;
  const ScannerConfig& sc_;
  const PolygonBvh& bvh_;
  std::span<const sim::detail::MaterialTerms> terms_;
  Rng& rng_;
};

// Rule 8: stable sort by range, merge returns closer than the separation.
int sort_and_merge(CandidateList& cands, double separation_m) {
  auto& it = cands.items;
  for (int i = 1; i < cands.size; ++i)
    for (auto k = static_cast<std::size_t>(i); k > 0 && it[k].range_m < it[k - 1].range_m; --k)
      std::swap(it[k], it[k - 1]);
  int merged = 0;
  for (int i = 0; i < cands.size; ++i) {
    const Candidate c = it[static_cast<std::size_t>(i)];
    if (merged > 0) {
      Candidate& prev = it[static_cast<std::size_t>(merged - 1)];
      if (c.range_m - prev.range_m < separation_m) {
        const double w = prev.intensity + c.intensity;
        if (w > 0.0) prev.range_m = (prev.range_m * prev.intensity + c.range_m * c.intensity) / w;
        if (c.intensity > prev.intensity) {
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
void report(const ScannerConfig& sc, const CandidateList& cands, int count, RenderedBeam3& out) {
  out.echo_count = 0;
  out.error = kErrorNone;
  bool too_near = false;
  for (int i = 0; i < count && out.echo_count < sc.max_echoes; ++i) {
    const Candidate& c = cands.items[static_cast<std::size_t>(i)];
    if (c.range_m < sc.min_range_m) {
      too_near = true;
      continue;
    }
    if (c.range_m > sc.max_range_m) break;
    Echo3& e = out.echoes[out.echo_count++];
    e.range_mm = static_cast<std::uint32_t>(std::llround(c.range_m * 1000.0));
    e.intensity = static_cast<std::uint32_t>(
        std::min<double>(kMaxIntensity, std::max(0.0, std::round(c.intensity))));
    e.label = c.label;
    e.object = c.object;
    e.true_point = c.point;
  }
  if (out.echo_count == 0) out.error = too_near ? kErrorTooNear : kErrorNoObject;
}

}  // namespace

Simulator3d::Simulator3d(Scene3d scene)
    : scene_(std::move(scene)), rig_(scene_.rig), bvh_(scene_polygons(scene_)) {
  for (const Material& m : scene_.materials)
    terms_.push_back(
        {std::cos(deg_to_rad(m.echo_window_deg)), m.intensity_noise * m.intensity_noise});
  const ScannerConfig& sc = scene_.scanner;
  for (int s = sc.amin; s <= sc.amax; ++s) step_angle_.push_back(sc.step_angle(s));
}

Ray3 Simulator3d::beam_ray(double t_s, double rig_angle, int step) const {
  const ScannerConfig& sc = scene_.scanner;
  if (step < sc.amin || step > sc.amax)
    throw std::out_of_range("beam_ray: step " + std::to_string(step) + " outside " +
                            std::to_string(sc.amin) + ".." + std::to_string(sc.amax));
  return rig_.beam(pose_at(t_s), rig_angle, step_angle_[static_cast<std::size_t>(step - sc.amin)]);
}

void Simulator3d::render_scan(double scan_start_time_s, const RigAngle& angle,
                              const ScanOptions& options, RenderedScan3& out) const {
  const ScannerConfig& sc = scene_.scanner;
  const int first = options.first_step < 0 ? sc.amin : options.first_step;
  const int last = options.last_step < 0 ? sc.amax : options.last_step;
  if (first < sc.amin || last > sc.amax || first > last)
    throw std::out_of_range("render_scan: steps " + std::to_string(first) + ".." +
                            std::to_string(last) + " outside " + std::to_string(sc.amin) + ".." +
                            std::to_string(sc.amax));
  out.start_time_s = scan_start_time_s;
  out.first_step = first;
  out.last_step = last;
  out.start_pose = pose_at(scan_start_time_s);  // step 0, as in 2D
  out.start_rig_angle = angle.angle_at(scan_start_time_s);
  out.end_time_s = scan_start_time_s + sc.step_time(last);
  out.end_pose = pose_at(out.end_time_s);
  out.end_rig_angle = angle.angle_at(out.end_time_s);
  out.beams.resize(static_cast<std::size_t>(last - first + 1));
  for (int s = first; s <= last; ++s)
    render_beam_into(scan_start_time_s, angle, s, out.beams[static_cast<std::size_t>(s - first)]);
}

RenderedBeam3 Simulator3d::render_beam(double scan_start_time_s, const RigAngle& angle,
                                       int step) const {
  const ScannerConfig& sc = scene_.scanner;
  if (step < sc.amin || step > sc.amax)
    throw std::out_of_range("render_beam: step " + std::to_string(step) + " outside " +
                            std::to_string(sc.amin) + ".." + std::to_string(sc.amax));
  RenderedBeam3 b;
  render_beam_into(scan_start_time_s, angle, step, b);
  return b;
}

void Simulator3d::render_beam_into(double scan_start_time_s, const RigAngle& angle, int step,
                                   RenderedBeam3& out) const {
  const ScannerConfig& sc = scene_.scanner;
  // Rule 1: pose and rig angle at the beam's own instant of the revolution.
  const double t = scan_start_time_s + sc.step_time(step);
  const Ray3 ray = rig_.beam(pose_at(t), angle.angle_at(t),
                             step_angle_[static_cast<std::size_t>(step - sc.amin)]);
  // Noise per (seed, scan start in whole microseconds, step), keyed as in 2D.
  const auto time_key = std::bit_cast<std::uint64_t>(std::llround(scan_start_time_s * 1e6));
  Rng rng(sim::mix64(scene_.seed ^
                     sim::mix64(time_key ^ sim::mix64(static_cast<std::uint64_t>(step)))));

  const BeamTracer tracer(scene_, bvh_, terms_, rng);
  CandidateList cands;
  tracer.trace(ray.origin, ray.direction, cands);
  tracer.mix_jumping_edge(ray, cands);
  tracer.add_noise(cands);
  report(sc, cands, sort_and_merge(cands, sc.echo_separation_m), out);
}

}  // namespace refmap::sim3d
