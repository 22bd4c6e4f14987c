#include "tools/sim/raytracer.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

#include "tools/sim/rng.hpp"

namespace refmap::sim {

const char* to_string(EchoLabel label) {
  switch (label) {
    case EchoLabel::real_surface:
      return "real_surface";
    case EchoLabel::mirror_surface:
      return "mirror_surface";
    case EchoLabel::glass_surface:
      return "glass_surface";
    case EchoLabel::metal_surface:
      return "metal_surface";
    case EchoLabel::mirrored_phantom:
      return "mirrored_phantom";
    case EchoLabel::through_glass:
      return "through_glass";
    case EchoLabel::mixed_edge:
      return "mixed_edge";
  }
  return "?";
}

char label_code(EchoLabel label) {
  switch (label) {
    case EchoLabel::real_surface:
      return 'r';
    case EchoLabel::mirror_surface:
      return 'm';
    case EchoLabel::glass_surface:
      return 'g';
    case EchoLabel::metal_surface:
      return 's';
    case EchoLabel::mirrored_phantom:
      return 'p';
    case EchoLabel::through_glass:
      return 't';
    case EchoLabel::mixed_edge:
      return 'j';
  }
  return '?';
}

namespace {

// Segments of the objects the scan plane cuts (z range holds the scanner height).
std::vector<Segment> scene_segments(const Scene& scene) {
  std::vector<Segment> out;
  for (std::uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
    const Object& o = scene.objects[oi];
    if (scene.scanner.height_m < o.zmin || scene.scanner.height_m > o.zmax) continue;
    for (std::size_t k = 0; k + 1 < o.points.size(); ++k) {
      const Vec2 a = o.points[k];
      const Vec2 b = o.points[k + 1];
      const Vec2 e = b - a;
      const double len = norm(e);
      out.push_back({a, b, {-e.y / len, e.x / len}, oi, static_cast<std::uint32_t>(o.material)});
    }
  }
  return out;
}

// A return before merging, noise and range limits.
struct Candidate {
  double range_m = 0.0;
  double intensity = 0.0;
  double noise_var = 0.0;  // variance of the multiplicative intensity noise
  EchoLabel label = EchoLabel::real_surface;
  std::uint32_t object = kNoObject;
  Vec2 point;
};

// Fixed capacity: the tracer stops adding once full (allocation free).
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

Vec2 rotate(Vec2 v, double c, double s) { return {c * v.x - s * v.y, s * v.x + c * v.y}; }

// Ray o + t d (d unit) entering the disc (c, r) from outside: the entry t, or nothing.
std::optional<double> enter_disc(Vec2 o, Vec2 d, Vec2 c, double r) {
  const Vec2 oc = o - c;
  const double b = dot(oc, d);
  const double q = dot(oc, oc) - r * r;
  if (q <= 0.0 || b >= 0.0) return std::nullopt;  // starts inside, or moves away
  const double disc = b * b - q;
  if (disc < 0.0) return std::nullopt;
  return -b - std::sqrt(disc);
}

// Two hits lie on one continuous surface: the same segment or neighbours sharing an end point.
bool continuous(const Segment& p, const Segment& q) {
  if (&p == &q) return true;
  constexpr double eps = 1e-9;
  for (Vec2 u : {p.a, p.b})
    for (Vec2 v : {q.a, q.b})
      if (norm(u - v) < eps) return true;
  return false;
}

}  // namespace

Simulator::Simulator(Scene scene) : scene_(std::move(scene)), grid_(scene_segments(scene_)) {
  for (const Material& m : scene_.materials)
    terms_.push_back(
        {std::cos(deg_to_rad(m.echo_window_deg)), m.intensity_noise * m.intensity_noise});
  const ScannerConfig& sc = scene_.scanner;
  for (int s = sc.amin; s <= sc.amax; ++s)
    step_dir_.push_back({std::cos(sc.step_angle(s)), std::sin(sc.step_angle(s))});
}

void Simulator::render_scan(double scan_start_time_s, const ScanOptions& options,
                            RenderedScan& out) const {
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
  out.start_pose = pose_at(scan_start_time_s);
  out.end_time_s = scan_start_time_s + sc.step_time(last);
  out.end_pose = pose_at(out.end_time_s);
  out.beams.resize(static_cast<std::size_t>(last - first + 1));  // no-op once warmed up
  for (int s = first; s <= last; ++s)
    render_beam_into(scan_start_time_s, s, out.beams[static_cast<std::size_t>(s - first)]);
}

RenderedBeam Simulator::render_beam(double scan_start_time_s, int step) const {
  const ScannerConfig& sc = scene_.scanner;
  if (step < sc.amin || step > sc.amax)
    throw std::out_of_range("render_beam: step " + std::to_string(step) + " outside " +
                            std::to_string(sc.amin) + ".." + std::to_string(sc.amax));
  RenderedBeam b;
  render_beam_into(scan_start_time_s, step, b);
  return b;
}

namespace {

// One beam's work, in the order of the physics rules of docs/scene-format.md.
class BeamTracer {
 public:
  BeamTracer(const Scene& scene, const SegmentGrid& grid,
             std::span<const detail::MaterialTerms> terms, Rng& rng)
      : scene_(scene), sc_(scene.scanner), grid_(grid), terms_(terms), rng_(rng) {}

  // Rule 2-4: follow the beam, reflecting at mirror/metal, passing glass, stopping at diffuse.
  void trace(Vec2 origin, Vec2 dir, CandidateList& cands) const {
    const auto segs = grid_.segments();
    Vec2 o = origin;
    Vec2 d = dir;
    double path = 0.0;      // m along the folded path
    double gain = 1.0;      // round-trip power factor of the path so far
    double path_var = 0.0;  // intensity-noise variance picked up from reflectors on the path
    bool mirrored = false;
    bool behind_glass = false;
    int bounces = 0;
    std::uint32_t skip = kNoSegment;
    for (int crossings = 0; crossings < CandidateList::kCapacity; ++crossings) {
      const double t_max = sc_.max_range_m + sc_.echo_separation_m - path;
      if (t_max <= 0.0) return;
      const auto hit = grid_.first_hit(o, d, t_max, skip);
      if (mirrored && sc_.self_radius_m > 0.0) {  // back at the robot itself
        const auto t_self = enter_disc(o, d, origin, sc_.self_radius_m);
        if (t_self && *t_self <= t_max && (!hit || *t_self < hit->t)) {
          const Vec2 p = o + *t_self * d;
          const double cos_a = std::abs(dot(d, (1.0 / sc_.self_radius_m) * (p - origin)));
          add(cands, path + *t_self, gain * sc_.self_albedo * std::sqrt(cos_a), path_var,
              EchoLabel::mirrored_phantom, kSelfObject, p);
          return;
        }
      }
      if (!hit) return;
      const Segment& seg = segs[hit->segment];
      const Material& mat = scene_.materials[seg.material];
      const detail::MaterialTerms& terms = terms_[seg.material];
      const double range = path + hit->t;
      const Vec2 p = o + hit->t * d;
      const double cos_a = std::min(1.0, std::abs(dot(d, seg.normal)));
      const EchoLabel label = mirrored       ? EchoLabel::mirrored_phantom
                              : behind_glass ? EchoLabel::through_glass
                                             : surface_label(mat.kind);
      // Thesis eq. 7.4: k * cos^n(alpha); add() applies eq. 7.5 (1/d^2).
      const double k_cos = gain * mat.peak * std::pow(cos_a, mat.exponent);
      if (mat.kind == MaterialKind::diffuse) {
        add(cands, range, k_cos, path_var + terms.noise_var, label, seg.object, p);
        return;
      }
      // Specular kinds echo from their surface only near normal incidence.
      if (cos_a >= terms.cos_window && chance(mat.echo_probability))
        add(cands, range, k_cos, path_var + terms.noise_var, label, seg.object, p);
      if (mat.kind == MaterialKind::glass) {
        gain *= mat.transmittance * mat.transmittance;
        behind_glass = true;
      } else {
        if (++bounces > sc_.max_bounces) return;
        gain *= mat.reflectance * mat.reflectance;
        path_var += terms.noise_var;
        d = reflect(d, seg.normal);
        mirrored = true;
      }
      if (gain <= 0.0) return;
      o = p;
      path = range;
      skip = hit->segment;
    }
  }

  // Rule 5: the footprint straddles a depth step between two diffuse surfaces.
  void mix_jumping_edge(Vec2 origin, Vec2 dir, CandidateList& cands) const {
    if (!scene_.noise || sc_.beam_divergence_deg <= 0.0 || sc_.mixed_probability <= 0.0 ||
        cands.size == 0 || cands.items[0].label != EchoLabel::real_surface)
      return;
    const auto segs = grid_.segments();
    const double half = 0.5 * deg_to_rad(sc_.beam_divergence_deg);
    const auto left =
        grid_.first_hit(origin, rotate(dir, std::cos(half), std::sin(half)), sc_.max_range_m);
    const auto right =
        grid_.first_hit(origin, rotate(dir, std::cos(half), -std::sin(half)), sc_.max_range_m);
    if (!left || !right || continuous(segs[left->segment], segs[right->segment])) return;
    if (scene_.materials[segs[left->segment].material].kind != MaterialKind::diffuse ||
        scene_.materials[segs[right->segment].material].kind != MaterialKind::diffuse)
      return;
    if (std::abs(left->t - right->t) <= sc_.echo_separation_m || !chance(sc_.mixed_probability))
      return;
    const double near = std::min(left->t, right->t);
    const double far = std::max(left->t, right->t);
    Candidate& c = cands.items[0];  // the nearest: tracing adds in range order
    c.range_m = near + rng_.uniform() * (far - near);
    c.label = EchoLabel::mixed_edge;
    c.point = origin + c.range_m * dir;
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

  // Rule 7 (detection) and eq. 7.5: intensity falls with the square of the total path.
  void add(CandidateList& cands, double range, double k_cos, double noise_var, EchoLabel label,
           std::uint32_t object, Vec2 p) const {
    const double intensity = sc_.reference_intensity * k_cos / (range * range);
    if (intensity >= sc_.min_intensity) cands.add({range, intensity, noise_var, label, object, p});
  }

  const Scene& scene_;
  const ScannerConfig& sc_;
  const SegmentGrid& grid_;
  std::span<const detail::MaterialTerms> terms_;
  Rng& rng_;
};

// Rule 8: sort by range (stable insertion sort of a handful of items: the same order on every
// standard library) and merge returns closer than the separation. Returns the count left.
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
void report(const ScannerConfig& sc, const CandidateList& cands, int count, RenderedBeam& out) {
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
    Echo& e = out.echoes[out.echo_count++];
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

void Simulator::render_beam_into(double scan_start_time_s, int step, RenderedBeam& out) const {
  const ScannerConfig& sc = scene_.scanner;
  // Rule 1: each step is measured from the pose at its own instant of the revolution.
  const Pose2 pose = pose_at(scan_start_time_s + sc.step_time(step));
  const Vec2 origin{pose.x, pose.y};
  const Vec2 dir = rotate(step_dir_[static_cast<std::size_t>(step - sc.amin)], std::cos(pose.yaw),
                          std::sin(pose.yaw));
  // Noise per (seed, scan start in whole microseconds, step): independent of rendering order.
  const auto time_key = std::bit_cast<std::uint64_t>(std::llround(scan_start_time_s * 1e6));
  Rng rng(mix64(scene_.seed ^ mix64(time_key ^ mix64(static_cast<std::uint64_t>(step)))));

  const BeamTracer tracer(scene_, grid_, terms_, rng);
  CandidateList cands;
  tracer.trace(origin, dir, cands);
  tracer.mix_jumping_edge(origin, dir, cands);
  tracer.add_noise(cands);
  report(sc, cands, sort_and_merge(cands, sc.echo_separation_m), out);
}

}  // namespace refmap::sim
