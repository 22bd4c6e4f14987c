#include "tools/eval/map3d_score.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <tuple>
#include <nlohmann/json.hpp>
#include <unordered_set>

#include "tools/sim/world3d/rig.hpp"

namespace refmap::eval3d {

namespace {

Eigen::Vector3d to_eigen(const sim3d::Vec3& v) { return {v.x, v.y, v.z}; }

// A planar convex polygon of the scene, with what it is made of.
struct Face {
  std::vector<Eigen::Vector3d> corners;
  Eigen::Vector3d normal{0.0, 0.0, 1.0};
  sim3d::MaterialKind kind = sim3d::MaterialKind::diffuse;
  std::size_t object = 0;

  double plane_distance(const Eigen::Vector3d& p) const { return normal.dot(p - corners[0]); }
  // p (in the plane) inside the polygon grown by `margin`.
  bool contains(const Eigen::Vector3d& p, double margin = 0.0) const {
    const std::size_t n = corners.size();
    bool inside = true;
    for (std::size_t i = 0; i < n && inside; ++i) {
      const Eigen::Vector3d& a = corners[i];
      const Eigen::Vector3d& b = corners[(i + 1) % n];
      const Eigen::Vector3d inward = normal.cross(b - a).normalized();
      inside = inward.dot(p - a) >= -margin;
    }
    return inside;
  }
  double distance(const Eigen::Vector3d& p) const {
    const double h = plane_distance(p);
    const Eigen::Vector3d q = p - h * normal;
    if (contains(q)) return std::abs(h);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < corners.size(); ++i) {
      const Eigen::Vector3d& a = corners[i];
      const Eigen::Vector3d ab = corners[(i + 1) % corners.size()] - a;
      const double t = std::clamp(ab.dot(p - a) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + t * ab - p).norm());
    }
    return best;
  }
  // Parameter t in (0, 1) where the segment from -> to crosses the polygon, if it does.
  std::optional<double> crossing(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
    const double hf = plane_distance(from), ht = plane_distance(to);
    if ((hf > 0.0) == (ht > 0.0) || hf == ht) return std::nullopt;
    const double t = hf / (hf - ht);
    if (!contains(from + t * (to - from), 1e-9)) return std::nullopt;
    return t;
  }
  double area() const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t i = 1; i + 1 < corners.size(); ++i) sum += (corners[i] - corners[0]).cross(corners[i + 1] - corners[0]);
    return 0.5 * sum.norm();
  }
  // Points on a grid of `step` over the polygon.
  std::vector<Eigen::Vector3d> samples(double step) const {
    const Eigen::Vector3d u = (corners[1] - corners[0]).normalized();
    const Eigen::Vector3d v = normal.cross(u);
    double u0 = 0, u1 = 0, v0 = 0, v1 = 0;
    for (const auto& c : corners) {
      u0 = std::min(u0, u.dot(c - corners[0]));
      u1 = std::max(u1, u.dot(c - corners[0]));
      v0 = std::min(v0, v.dot(c - corners[0]));
      v1 = std::max(v1, v.dot(c - corners[0]));
    }
    std::vector<Eigen::Vector3d> out;
    for (double a = u0 + 0.5 * step; a < u1; a += step) {
      for (double b = v0 + 0.5 * step; b < v1; b += step) {
        const Eigen::Vector3d p = corners[0] + a * u + b * v;
        if (contains(p)) out.push_back(p);
      }
    }
    return out;
  }
};

std::vector<Face> faces_of(const sim3d::Scene3d& scene) {
  std::vector<Face> faces;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    for (const auto& polygon : scene.objects[o].faces) {
      if (polygon.size() < 3) continue;
      Face f;
      for (const auto& c : polygon) f.corners.push_back(to_eigen(c));
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      for (std::size_t i = 1; i + 1 < f.corners.size(); ++i)
        n += (f.corners[i] - f.corners[0]).cross(f.corners[i + 1] - f.corners[0]);
      if (n.norm() < 1e-12) continue;
      f.normal = n.normalized();
      f.kind = scene.materials[scene.objects[o].material].kind;
      f.object = o;
      faces.push_back(std::move(f));
    }
  }
  return faces;
}

// The occupied voxels by integer key, for "an occupied voxel within r" queries.
class VoxelSet {
 public:
  VoxelSet(std::span<const Eigen::Vector3f> centres, double resolution) : res_(resolution) {
    set_.reserve(centres.size() * 2);
    for (const auto& c : centres) set_.insert(key(c.cast<double>()));
  }
  bool near(const Eigen::Vector3d& p, double radius) const {
    const int reach = static_cast<int>(std::ceil(radius / res_));
    const Eigen::Vector3i k = index(p);
    for (int dx = -reach; dx <= reach; ++dx)
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dz = -reach; dz <= reach; ++dz) {
          const Eigen::Vector3i q = k + Eigen::Vector3i(dx, dy, dz);
          if (!set_.count(pack(q))) continue;
          const Eigen::Vector3d centre = (q.cast<double>() + Eigen::Vector3d::Constant(0.5)) * res_;
          if ((centre - p).norm() <= radius) return true;
        }
    return false;
  }

 private:
  Eigen::Vector3i index(const Eigen::Vector3d& p) const {
    return {static_cast<int>(std::floor(p.x() / res_)), static_cast<int>(std::floor(p.y() / res_)),
            static_cast<int>(std::floor(p.z() / res_))};
  }
  static std::int64_t pack(const Eigen::Vector3i& k) {
    constexpr std::int64_t kBias = 1 << 20, kMask = (1 << 21) - 1;
    return ((k.x() + kBias) & kMask) << 42 | ((k.y() + kBias) & kMask) << 21 | ((k.z() + kBias) & kMask);
  }
  std::int64_t key(const Eigen::Vector3d& p) const { return pack(index(p)); }
  double res_;
  std::unordered_set<std::int64_t> set_;
};

const char* kind_name(sim3d::MaterialKind k) { return k == sim3d::MaterialKind::mirror ? "mirror" : "glass"; }

// Width along the side farther from the vertical, height along the one nearer to it.
std::pair<double, double> width_height(const std::vector<Eigen::Vector3d>& c) {
  const Eigen::Vector3d a = c[1] - c[0], b = c[2] - c[1];
  const bool a_vertical = std::abs(a.normalized().z()) > std::abs(b.normalized().z());
  return a_vertical ? std::pair{b.norm(), a.norm()} : std::pair{a.norm(), b.norm()};
}

bool reflective(sim3d::MaterialKind k) { return k == sim3d::MaterialKind::mirror || k == sim3d::MaterialKind::glass; }

}  // namespace

std::vector<Eigen::Vector3d> sweep_origins(const sim3d::Scene3d& scene) {
  std::vector<Eigen::Vector3d> out;
  if (!(scene.rig.rpm > 0.0)) return out;
  const double half_turn_s = 30.0 / scene.rig.rpm;
  const sim3d::RigGeometry geometry(scene.rig);
  const sim3d::ConstantRateRig rig(scene.rig);
  const double duration = scene.trajectory.duration();
  for (double t = 0.5 * half_turn_s; t <= duration; t += half_turn_s) {
    out.push_back(to_eigen(geometry.optical_centre(scene.trajectory.pose_at(t), rig.angle_at(t))));
  }
  return out;
}

Map3dScore score_map3d(const sim3d::Scene3d& scene, std::span<const Eigen::Vector3f> occupied,
                       double resolution_m, std::span<const FoundObject3d> found,
                       std::span<const Eigen::Vector3d> origins, const Map3dScoreOptions& options) {
  Map3dScore score;
  const std::vector<Face> faces = faces_of(scene);
  const double near = options.near_voxels * resolution_m;

  // Phantoms: occupied voxels far from every real surface.
  score.occupied_voxels = occupied.size();
  for (const Eigen::Vector3f& c : occupied) {
    const Eigen::Vector3d p = c.cast<double>();
    bool real = false;
    for (const Face& f : faces) {
      if (std::abs(f.plane_distance(p)) > near) continue;
      if (f.distance(p) <= near) {
        real = true;
        break;
      }
    }
    score.phantom_voxels += !real;
  }
  score.phantom_fraction =
      score.occupied_voxels ? static_cast<double>(score.phantom_voxels) / static_cast<double>(score.occupied_voxels) : 0.0;

  const VoxelSet voxels(occupied, resolution_m);

  // Truth mirrors and panes, matched to the found objects.
  std::vector<bool> matched(found.size(), false);
  double mirror_area_hit = 0.0, mirror_area = 0.0;
  for (const Face& f : faces) {
    if (!reflective(f.kind)) continue;
    TruthObjectScore3d t;
    t.id = scene.objects[f.object].id;
    t.truth_kind = kind_name(f.kind);
    std::tie(t.width_m, t.height_m) = width_height(f.corners);
    double best = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d truth_centre = [&] {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      for (const auto& c : f.corners) s += c;
      return Eigen::Vector3d(s / static_cast<double>(f.corners.size()));
    }();
    for (std::size_t i = 0; i < found.size(); ++i) {
      const auto& o = found[i];
      const Eigen::Vector3d centre = 0.25 * (o.corners[0] + o.corners[1] + o.corners[2] + o.corners[3]);
      const Eigen::Vector3d n = (o.corners[1] - o.corners[0]).cross(o.corners[2] - o.corners[1]);
      if (n.norm() < 1e-12) continue;
      if (std::abs(n.normalized().dot(f.normal)) < std::cos(options.match_angle_rad)) continue;
      const double h = f.plane_distance(centre);
      if (std::abs(h) > options.match_plane_m) continue;
      if (!f.contains(centre - h * f.normal, options.match_margin_m)) continue;
      matched[i] = true;
      const double d = (centre - truth_centre).norm();
      if (d < best) {
        best = d;
        t.found_index = static_cast<int>(i);
      }
    }
    if (t.found_index >= 0) {
      const auto& o = found[static_cast<std::size_t>(t.found_index)];
      t.found_kind = o.kind;
      t.found_width_m = o.width_m;
      t.found_height_m = o.height_m;
      t.width_error_m = o.width_m - t.width_m;
      t.height_error_m = o.height_m - t.height_m;
      for (std::size_t k = 0; k < 4 && k < f.corners.size(); ++k) {
        double nearest = std::numeric_limits<double>::infinity();
        for (const auto& c : o.corners) nearest = std::min(nearest, (c - f.corners[k]).norm());
        t.corner_errors_m[k] = nearest;
        t.max_corner_error_m = std::max(t.max_corner_error_m, nearest);
      }
    }
    const auto samples = f.samples(options.sample_step_m);
    std::size_t hit = 0;
    for (const auto& s : samples) hit += voxels.near(s, near);
    t.coverage = samples.empty() ? 0.0 : static_cast<double>(hit) / static_cast<double>(samples.size());
    if (f.kind == sim3d::MaterialKind::mirror) {
      mirror_area += f.area();
      mirror_area_hit += t.coverage * f.area();
    }
    score.objects.push_back(std::move(t));
  }
  for (const bool m : matched) score.false_objects += !m;
  score.mirror_coverage = mirror_area > 0.0 ? mirror_area_hit / mirror_area : 0.0;

  // Behind glass: samples of the other real surfaces that some origin sees through a pane, with
  // nothing opaque (mirrors included) in between.
  std::vector<const Face*> panes;
  for (const Face& f : faces)
    if (f.kind == sim3d::MaterialKind::glass) panes.push_back(&f);
  std::size_t kept = 0;
  if (!panes.empty()) {
    for (const Face& f : faces) {
      if (f.kind == sim3d::MaterialKind::glass) continue;
      for (const Eigen::Vector3d& s : f.samples(options.sample_step_m)) {
        bool visible = false;
        for (const Eigen::Vector3d& origin : origins) {
          if (f.normal.dot(origin - s) == 0.0) continue;
          bool through = false;
          for (const Face* pane : panes) through = through || pane->crossing(origin, s).has_value();
          if (!through) continue;
          // Unobstructed up to 1 cm before the sample (its own face may be grazed).
          const Eigen::Vector3d end = s + (origin - s).normalized() * 0.01;
          bool blocked = false;
          for (const Face& g : faces) {
            if (&g == &f || g.kind == sim3d::MaterialKind::glass) continue;
            if (g.crossing(origin, end)) {
              blocked = true;
              break;
            }
          }
          if (!blocked) {
            visible = true;
            break;
          }
        }
        if (!visible) continue;
        ++score.behind_glass_samples;
        kept += voxels.near(s, near);
      }
    }
  }
  score.behind_glass_kept = score.behind_glass_samples
                                ? static_cast<double>(kept) / static_cast<double>(score.behind_glass_samples)
                                : 1.0;
  return score;
}

nlohmann::json to_json(const Map3dScore& score) {
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& t : score.objects) {
    objects.push_back({{"id", t.id},
                       {"truth_kind", t.truth_kind},
                       {"found_kind", t.found_kind},
                       {"found_index", t.found_index},
                       {"width_m", t.width_m},
                       {"height_m", t.height_m},
                       {"found_width_m", t.found_width_m},
                       {"found_height_m", t.found_height_m},
                       {"width_error_m", t.width_error_m},
                       {"height_error_m", t.height_error_m},
                       {"corner_errors_m", t.corner_errors_m},
                       {"max_corner_error_m", t.max_corner_error_m},
                       {"coverage", t.coverage}});
  }
  return {{"occupied_voxels", score.occupied_voxels},
          {"phantom_voxels", score.phantom_voxels},
          {"phantom_fraction", score.phantom_fraction},
          {"objects", objects},
          {"false_objects", score.false_objects},
          {"behind_glass_samples", score.behind_glass_samples},
          {"behind_glass_kept", score.behind_glass_kept},
          {"mirror_coverage", score.mirror_coverage}};
}

}  // namespace refmap::eval3d
