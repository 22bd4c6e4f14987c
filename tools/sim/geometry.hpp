// 2D geometry for the simulator. World frame: x forward, y left, z up, yaw counter-clockwise
// (radians). All lengths in metres.
#pragma once

#include <cmath>
#include <numbers>

namespace refmap::sim {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
constexpr Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
constexpr double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
constexpr double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline double norm(Vec2 a) { return std::hypot(a.x, a.y); }

// Pose of the scanner in the world (world <- scanner). The scanner's step AFRT looks along +x of
// this frame.
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;  // rad, CCW
};

// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  a = std::fmod(a, two_pi);
  if (a <= -std::numbers::pi) a += two_pi;
  if (a > std::numbers::pi) a -= two_pi;
  return a;
}

constexpr double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }

// Mirror reflection of direction d about a surface with unit normal n (angle in = angle out).
constexpr Vec2 reflect(Vec2 d, Vec2 n) { return d - (2.0 * dot(d, n)) * n; }

// Mirror image of point p across the line through a with unit normal n.
constexpr Vec2 mirror_point(Vec2 p, Vec2 a, Vec2 n) { return p - (2.0 * dot(p - a, n)) * n; }

}  // namespace refmap::sim
