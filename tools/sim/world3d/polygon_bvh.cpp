#include "tools/sim/world3d/polygon_bvh.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <utility>

namespace refmap::sim3d {

namespace {

constexpr std::uint32_t kLeafSize = 2;
constexpr std::size_t kStackDepth = 64;  // a median-split tree of 2^32 polygons is 32 deep

double axis(Vec3 v, int a) { return a == 0 ? v.x : (a == 1 ? v.y : v.z); }

// Slab test: the entry distance of o + t d into the box if it is entered within [0, t_max].
bool enters(const Aabb& b, Vec3 o, Vec3 inv_d, double t_max, double& t_enter) {
  double lo = 0.0;
  double hi = t_max;
  for (int a = 0; a < 3; ++a) {
    const double inv = axis(inv_d, a);
    double t0 = (axis(b.lo, a) - axis(o, a)) * inv;
    double t1 = (axis(b.hi, a) - axis(o, a)) * inv;
    if (t0 > t1) std::swap(t0, t1);
    // A zero direction component gives inf/nan: inside the slab gives (-inf, inf), outside an
    // empty interval; nan (0 * inf on the boundary) is treated as inside.
    if (t0 > lo) lo = t0;
    if (t1 < hi) hi = t1;
    if (lo > hi) return false;
  }
  t_enter = lo;
  return true;
}

}  // namespace

Polygon make_polygon(std::vector<Vec3> corners, std::uint32_t object, std::uint32_t material) {
  Polygon p;
  p.object = object;
  p.material = material;
  Vec3 n;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Vec3 a = corners[i];
    const Vec3 b = corners[(i + 1) % corners.size()];
    n = n + Vec3{(a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y)};
  }
  p.normal = normalized(n);
  p.offset = dot(p.normal, corners[0]);
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Vec3 e = corners[(i + 1) % corners.size()] - corners[i];
    p.inward.push_back(normalized(cross(p.normal, e)));
    p.box.add(corners[i]);
  }
  p.corners = std::move(corners);
  return p;
}

std::optional<double> intersect(const Polygon& p, Vec3 o, Vec3 d, double t_max) {
  const double denom = dot(p.normal, d);
  if (std::abs(denom) < 1e-12) return std::nullopt;  // parallel: grazing rays see nothing
  const double t = (p.offset - dot(p.normal, o)) / denom;
  if (!(t > 1e-9 && t <= t_max)) return std::nullopt;
  const Vec3 x = o + t * d;
  constexpr double edge_eps = 1e-9;  // edges belong to both neighbours: no leaks between faces
  for (std::size_t k = 0; k < p.corners.size(); ++k)
    if (dot(x - p.corners[k], p.inward[k]) < -edge_eps) return std::nullopt;
  return t;
}

PolygonBvh::PolygonBvh(std::vector<Polygon> polygons) : polygons_(std::move(polygons)) {
  order_.resize(polygons_.size());
  for (std::uint32_t i = 0; i < order_.size(); ++i) order_[i] = i;
  nodes_.reserve(2 * polygons_.size() + 1);
  nodes_.push_back({});
  if (!polygons_.empty()) build(0, 0, static_cast<std::uint32_t>(polygons_.size()));
}

void PolygonBvh::build(std::uint32_t node, std::uint32_t first, std::uint32_t count) {
  Aabb box;
  Aabb centres;
  for (std::uint32_t i = first; i < first + count; ++i) {
    box.add(polygons_[order_[i]].box);
    centres.add(polygons_[order_[i]].box.centre());
  }
  nodes_[node].box = box;
  if (count <= kLeafSize) {
    nodes_[node].first = first;
    nodes_[node].count = count;
    return;
  }
  const Vec3 extent = centres.hi - centres.lo;
  const int split =
      extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
  const std::uint32_t half = count / 2;
  const auto begin = order_.begin() + first;
  std::nth_element(begin, begin + half, begin + count, [&](std::uint32_t a, std::uint32_t b) {
    const double ca = axis(polygons_[a].box.centre(), split);
    const double cb = axis(polygons_[b].box.centre(), split);
    return ca < cb || (ca == cb && a < b);
  });
  const auto left = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back({});
  nodes_.push_back({});
  nodes_[node].first = left;
  nodes_[node].count = 0;
  build(left, first, half);
  build(left + 1, first + half, count - half);
}

std::optional<PolygonHit> PolygonBvh::first_hit(Vec3 o, Vec3 d, double t_max,
                                                std::uint32_t skip) const {
  if (polygons_.empty()) return std::nullopt;
  const Vec3 inv{1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
  PolygonHit best{t_max, kNoPolygon};
  std::array<std::uint32_t, kStackDepth> stack{};
  std::size_t top = 0;
  double t_enter = 0.0;
  if (!enters(nodes_[0].box, o, inv, t_max, t_enter)) return std::nullopt;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (!enters(n.box, o, inv, best.t, t_enter)) continue;  // farther than the best so far
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
        const std::uint32_t pi = order_[i];
        if (pi == skip) continue;
        const auto t = intersect(polygons_[pi], o, d, best.t);
        if (t && (*t < best.t || (*t == best.t && pi < best.polygon))) best = {*t, pi};
      }
      continue;
    }
    // Visit the nearer child first (pushed last); the stack cannot overflow for a tree built by
    // median splits (depth <= 32 + 1).
    double t_left = 0.0;
    double t_right = 0.0;
    const bool hit_left = enters(nodes_[n.first].box, o, inv, best.t, t_left);
    const bool hit_right = enters(nodes_[n.first + 1].box, o, inv, best.t, t_right);
    if (hit_left && hit_right) {
      const bool left_first = t_left <= t_right;
      stack[top++] = left_first ? n.first + 1 : n.first;
      stack[top++] = left_first ? n.first : n.first + 1;
    } else if (hit_left) {
      stack[top++] = n.first;
    } else if (hit_right) {
      stack[top++] = n.first + 1;
    }
  }
  if (best.polygon == kNoPolygon) return std::nullopt;
  return best;
}

}  // namespace refmap::sim3d
