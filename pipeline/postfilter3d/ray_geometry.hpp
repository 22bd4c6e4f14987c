// Where an echo's beam (from its optical centre to the echo) meets an object's plane, shared by
// the storage chain, the filter chain and the map update. World frame, metres.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>

#include "pipeline/prefilter3d/plane_geometry.hpp"

namespace refmap::pipeline::postfilter3d {

struct PlaneCrossing {
  Eigen::Vector3f at{0.0f, 0.0f, 0.0f};  // on the plane
  Eigen::Vector2f uv{0.0f, 0.0f};        // in the rectangle's (u, v) about its centre
  float behind_m = 0.0f;                 // the echo's range past the crossing (negative: before)
};

// The beam origin -> p against the plane of `rect`, when the origin lies on its front side and
// the beam runs towards the plane.
inline std::optional<PlaneCrossing> cross_plane(const prefilter3d::PlaneRect& rect, const Eigen::Vector3f& origin,
                                                const Eigen::Vector3f& p) {
  const float h = rect.signed_distance(origin);
  if (!(h > 0.0f)) return std::nullopt;
  const Eigen::Vector3f d = p - origin;
  const float length = d.norm();
  if (!(length > 0.0f)) return std::nullopt;
  const Eigen::Vector3f dir = d / length;
  const float towards = -rect.normal.dot(dir);
  if (!(towards > 1e-4f)) return std::nullopt;
  const float t = h / towards;  // range of the crossing along the beam
  PlaneCrossing c;
  c.at = origin + t * dir;
  c.uv = rect.in_plane(c.at);
  c.behind_m = length - t;
  return c;
}

inline bool inside(const prefilter3d::PlaneRect& rect, const Eigen::Vector2f& uv, float margin) {
  return std::abs(uv.x()) <= 0.5f * rect.width_m + margin && std::abs(uv.y()) <= 0.5f * rect.height_m + margin;
}

// The beam crossed the rectangle grown by `margin` and p lies more than `depth` behind it.
inline bool through_grown(const prefilter3d::PlaneRect& rect, const Eigen::Vector3f& origin, const Eigen::Vector3f& p,
                          float margin, float depth) {
  const auto c = cross_plane(rect, origin, p);
  return c && c->behind_m > depth && inside(rect, c->uv, margin);
}

}  // namespace refmap::pipeline::postfilter3d
