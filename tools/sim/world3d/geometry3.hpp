// 3D geometry for the simulator's 3D world. World frame: x forward/east, y left/north, z up
// (the 2D scene frame with height added). All lengths in metres, angles in radians.
#pragma once

#include <algorithm>
#include <cmath>

namespace refmap::sim3d {

struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
constexpr double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalized(Vec3 a) { return (1.0 / norm(a)) * a; }

// Mirror reflection of direction d about a surface with unit normal n (angle in = angle out).
constexpr Vec3 reflect(Vec3 d, Vec3 n) { return d - (2.0 * dot(d, n)) * n; }

// Mirror image of point p across the plane through a with unit normal n.
constexpr Vec3 mirror_point(Vec3 p, Vec3 a, Vec3 n) { return p - (2.0 * dot(p - a, n)) * n; }

// Rotations about the frame axes by angle a (right-handed: positive turns y to z, z to x, x to y).
inline Vec3 rotate_x(Vec3 v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {v.x, c * v.y - s * v.z, s * v.y + c * v.z};
}
inline Vec3 rotate_y(Vec3 v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x + s * v.z, v.y, -s * v.x + c * v.z};
}
inline Vec3 rotate_z(Vec3 v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}

// Axis-aligned bounding box; empty until a point is added.
struct Aabb {
  Vec3 lo{1e300, 1e300, 1e300};
  Vec3 hi{-1e300, -1e300, -1e300};

  void add(Vec3 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  void add(const Aabb& b) {
    add(b.lo);
    add(b.hi);
  }
  Vec3 centre() const { return 0.5 * (lo + hi); }
};

}  // namespace refmap::sim3d
