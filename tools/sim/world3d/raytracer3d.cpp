#include "tools/sim/world3d/raytracer3d.hpp"

#include <cmath>
#include <optional>
#include <span>
#include <utility>

namespace refmap::sim3d {

namespace {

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

// Two hits lie on one continuous surface: the same polygon or neighbours sharing a corner.
bool continuous(const Polygon& p, const Polygon& q) {
  if (&p == &q) return true;
  for (Vec3 u : p.corners)
    for (Vec3 v : q.corners)
      if (norm(u - v) < 1e-9) return true;
  return false;
}

// The scene's polygons as the shared sim::BeamTracer sees them.
class PolygonWorld {
 public:
  using Point = Vec3;
  using Ray = Ray3;
  static constexpr std::uint32_t kNone = kNoPolygon;

  explicit PolygonWorld(const PolygonBvh& bvh) : bvh_(bvh), polygons_(bvh.polygons()) {}

  std::optional<sim::SurfaceHit> first_hit(Vec3 o, Vec3 d, double t_max,
                                           std::uint32_t skip) const {
    const auto hit = bvh_.first_hit(o, d, t_max, skip);
    if (!hit) return std::nullopt;
    return sim::SurfaceHit{hit->t, hit->polygon};
  }
  sim::Surface<Vec3> surface(std::uint32_t i) const {
    const Polygon& p = polygons_[i];
    return {p.normal, p.material, p.object};
  }
  // Renormalised: the error of a unit vector must not grow over several bounces.
  static Vec3 reflect(Vec3 d, Vec3 n) { return normalized(sim3d::reflect(d, n)); }
  bool continuous(std::uint32_t i, std::uint32_t j) const {
    return sim3d::continuous(polygons_[i], polygons_[j]);
  }
  // The footprint's edges, taken in the scan plane.
  static std::pair<Vec3, Vec3> footprint_edges(const Ray3& ray, double half) {
    const double c = std::cos(half);
    const double s = std::sin(half);
    return {c * ray.direction + s * ray.in_plane, c * ray.direction - s * ray.in_plane};
  }

 private:
  const PolygonBvh& bvh_;
  std::span<const Polygon> polygons_;
};

}  // namespace

Simulator3d::Simulator3d(Scene3d scene)
    : scene_(std::move(scene)),
      rig_(scene_.rig),
      bvh_(scene_polygons(scene_)),
      terms_(sim::material_terms(scene_.materials)) {
  const ScannerConfig& sc = scene_.scanner;
  for (int s = sc.amin; s <= sc.amax; ++s) step_angle_.push_back(sc.step_angle(s));
}

Ray3 Simulator3d::beam_ray(double t_s, double rig_angle, int step) const {
  const ScannerConfig& sc = scene_.scanner;
  sim::check_step(sc, step, "beam_ray");
  return rig_.beam(pose_at(t_s), rig_angle, step_angle_[static_cast<std::size_t>(step - sc.amin)]);
}

void Simulator3d::render_scan(double scan_start_time_s, const RigAngle& angle,
                              const ScanOptions& options, RenderedScan3& out) const {
  sim::begin_scan(scene_.scanner, scan_start_time_s, options,
                  [this](double t) { return pose_at(t); }, out);
  out.start_rig_angle = angle.angle_at(out.start_time_s);
  out.end_rig_angle = angle.angle_at(out.end_time_s);
  for (int s = out.first_step; s <= out.last_step; ++s)
    render_beam_into(scan_start_time_s, angle, s,
                     out.beams[static_cast<std::size_t>(s - out.first_step)]);
}

RenderedBeam3 Simulator3d::render_beam(double scan_start_time_s, const RigAngle& angle,
                                       int step) const {
  sim::check_step(scene_.scanner, step, "render_beam");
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
  Rng rng = sim::beam_rng(scene_.seed, scan_start_time_s, step);  // keyed as in 2D
  const PolygonWorld world(bvh_);
  const sim::BeamTracer<PolygonWorld> tracer(world, sc, scene_.noise, scene_.materials, terms_,
                                             rng);
  tracer.render(ray, out);
}

}  // namespace refmap::sim3d
