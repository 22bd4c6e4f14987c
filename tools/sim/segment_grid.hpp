// Nearest ray/segment intersection over a uniform grid (Amanatides & Woo 1987 traversal).
// Built once per scene; queries are const and allocation free.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "tools/sim/geometry.hpp"

namespace refmap::sim {

inline constexpr std::uint32_t kNoSegment = 0xFFFFFFFFU;

// One straight piece of an object, world frame.
struct Segment {
  Vec2 a;
  Vec2 b;
  Vec2 normal;                 // unit, left of a->b
  std::uint32_t object = 0;    // index into Scene::objects
  std::uint32_t material = 0;  // index into Scene::materials
};

struct RayHit {
  double t = 0.0;  // m along the unit direction
  std::uint32_t segment = kNoSegment;
};

// Ray o + t d (d unit) against segment s: t > t_min, or nothing. Hits at the end points count.
std::optional<double> intersect(Vec2 o, Vec2 d, const Segment& s, double t_min);

class SegmentGrid {
 public:
  explicit SegmentGrid(std::vector<Segment> segments);

  // Nearest hit with t_min < t <= t_max, ignoring segment `skip` (the surface the ray leaves).
  std::optional<RayHit> first_hit(Vec2 o, Vec2 d, double t_max,
                                  std::uint32_t skip = kNoSegment) const;
  // Same answer by testing every segment (reference for tests).
  std::optional<RayHit> first_hit_brute_force(Vec2 o, Vec2 d, double t_max,
                                              std::uint32_t skip = kNoSegment) const;

  std::span<const Segment> segments() const { return segments_; }

  static constexpr double kTMin = 1e-7;  // m: a ray never re-hits where it starts

 private:
  std::vector<Segment> segments_;
  Vec2 origin_;        // lower-left corner of the grid
  double cell_ = 1.0;  // m
  int nx_ = 0;
  int ny_ = 0;
  std::vector<std::uint32_t> cell_start_;  // CSR: cell c holds cell_items_[start[c], start[c+1])
  std::vector<std::uint32_t> cell_items_;
};

}  // namespace refmap::sim
