// Nearest-hit queries of rays against planar convex polygons: a bounding volume hierarchy
// (median split on the longest axis, slab tests), built once, queried without allocating.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "tools/sim/world3d/geometry3.hpp"

namespace refmap::sim3d {

inline constexpr std::uint32_t kNoPolygon = 0xFFFFFFFFU;

// A two-sided planar convex polygon with what the intersection test needs precomputed.
struct Polygon {
  std::vector<Vec3> corners;  // in order, counter-clockwise about `normal`
  Vec3 normal;                // unit, from the corner order (Newell)
  double offset = 0.0;        // dot(normal, corner) for every corner
  std::vector<Vec3> inward;   // per edge k (corner k to k+1): in-plane normal pointing inside
  std::uint32_t object = 0;   // index of the scene object it belongs to
  std::uint32_t material = 0;
  Aabb box;
};

// Builds the derived fields; corners must be planar and convex (the scene loader checks).
Polygon make_polygon(std::vector<Vec3> corners, std::uint32_t object, std::uint32_t material);

// Ray o + t d against one polygon: t in (0, t_max], or nothing (parallel, outside, behind).
std::optional<double> intersect(const Polygon& p, Vec3 o, Vec3 d, double t_max);

struct PolygonHit {
  double t = 0.0;  // distance along the unit direction (m)
  std::uint32_t polygon = kNoPolygon;
};

class PolygonBvh {
 public:
  explicit PolygonBvh(std::vector<Polygon> polygons);

  // Nearest polygon hit by o + t d (d unit), 0 < t <= t_max, ignoring polygon `skip` (the one
  // the ray leaves). Ties go to the lower polygon index, as a brute-force scan would.
  std::optional<PolygonHit> first_hit(Vec3 o, Vec3 d, double t_max,
                                      std::uint32_t skip = kNoPolygon) const;

  std::span<const Polygon> polygons() const { return polygons_; }

 private:
  struct Node {
    Aabb box;
    std::uint32_t first = 0;  // leaf: first index into order_; inner: left child (right = +1)
    std::uint32_t count = 0;  // leaf: number of polygons; 0 = inner node
  };
  void build(std::uint32_t node, std::uint32_t first, std::uint32_t count);

  std::vector<Polygon> polygons_;
  std::vector<std::uint32_t> order_;  // polygon indices, grouped by leaf
  std::vector<Node> nodes_;
};

}  // namespace refmap::sim3d
