#include "tools/sim/raytracer.hpp"

#include <cmath>
#include <optional>
#include <span>
#include <utility>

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

Vec2 rotate(Vec2 v, double c, double s) { return {c * v.x - s * v.y, s * v.x + c * v.y}; }

// The scan plane's segments as the shared BeamTracer sees them.
class SegmentWorld {
 public:
  using Point = Vec2;
  struct Ray {
    Vec2 origin;
    Vec2 direction;  // unit
  };
  static constexpr std::uint32_t kNone = kNoSegment;

  explicit SegmentWorld(const SegmentGrid& grid) : grid_(grid), segments_(grid.segments()) {}

  std::optional<SurfaceHit> first_hit(Vec2 o, Vec2 d, double t_max, std::uint32_t skip) const {
    const auto hit = grid_.first_hit(o, d, t_max, skip);
    if (!hit) return std::nullopt;
    return SurfaceHit{hit->t, hit->segment};
  }
  Surface<Vec2> surface(std::uint32_t i) const {
    const Segment& s = segments_[i];
    return {s.normal, s.material, s.object};
  }
  static Vec2 reflect(Vec2 d, Vec2 n) { return sim::reflect(d, n); }
  // One continuous surface: the same segment or neighbours sharing an end point.
  bool continuous(std::uint32_t i, std::uint32_t j) const {
    if (i == j) return true;
    const Segment& p = segments_[i];
    const Segment& q = segments_[j];
    constexpr double eps = 1e-9;
    for (Vec2 u : {p.a, p.b})
      for (Vec2 v : {q.a, q.b})
        if (norm(u - v) < eps) return true;
    return false;
  }
  // The footprint's edges: the beam turned by +-half the divergence.
  static std::pair<Vec2, Vec2> footprint_edges(const Ray& ray, double half) {
    return {rotate(ray.direction, std::cos(half), std::sin(half)),
            rotate(ray.direction, std::cos(half), -std::sin(half))};
  }

 private:
  const SegmentGrid& grid_;
  std::span<const Segment> segments_;
};

}  // namespace

Simulator::Simulator(Scene scene)
    : scene_(std::move(scene)),
      grid_(scene_segments(scene_)),
      terms_(material_terms(scene_.materials)) {
  const ScannerConfig& sc = scene_.scanner;
  for (int s = sc.amin; s <= sc.amax; ++s)
    step_dir_.push_back({std::cos(sc.step_angle(s)), std::sin(sc.step_angle(s))});
}

void Simulator::render_scan(double scan_start_time_s, const ScanOptions& options,
                            RenderedScan& out) const {
  begin_scan(scene_.scanner, scan_start_time_s, options,
             [this](double t) { return pose_at(t); }, out);
  for (int s = out.first_step; s <= out.last_step; ++s)
    render_beam_into(scan_start_time_s, s,
                     out.beams[static_cast<std::size_t>(s - out.first_step)]);
}

RenderedBeam Simulator::render_beam(double scan_start_time_s, int step) const {
  check_step(scene_.scanner, step, "render_beam");
  RenderedBeam b;
  render_beam_into(scan_start_time_s, step, b);
  return b;
}

void Simulator::render_beam_into(double scan_start_time_s, int step, RenderedBeam& out) const {
  const ScannerConfig& sc = scene_.scanner;
  // Rule 1: each step is measured from the pose at its own instant of the revolution.
  const Pose2 pose = pose_at(scan_start_time_s + sc.step_time(step));
  const SegmentWorld::Ray ray{
      {pose.x, pose.y},
      rotate(step_dir_[static_cast<std::size_t>(step - sc.amin)], std::cos(pose.yaw),
             std::sin(pose.yaw))};
  Rng rng = beam_rng(scene_.seed, scan_start_time_s, step);
  const SegmentWorld world(grid_);
  const BeamTracer<SegmentWorld> tracer(world, sc, scene_.noise, scene_.materials, terms_, rng);
  tracer.render(ray, out);
}

}  // namespace refmap::sim
