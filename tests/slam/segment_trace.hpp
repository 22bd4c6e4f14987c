// A scene of straight segments for the map-update tests, ray-traced here independently of
// slam/reflection: the first segment a ray meets, walls and mirrors alike.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

namespace refmap::slam::testing {

inline constexpr float kDeg = std::numbers::pi_v<float> / 180.0f;

struct Segment {
  Eigen::Vector2f a, b;
  bool mirror = false;
};

struct Hit {
  float t;    // along the ray, in units of `d`
  int index;  // of the segment hit
};

// The nearest segment the ray o + t d (t > 0) meets, `skip` left out (the one it leaves).
inline std::optional<Hit> trace(const std::vector<Segment>& segs, const Eigen::Vector2f& o,
                                const Eigen::Vector2f& d, int skip = -1) {
  std::optional<Hit> best;
  for (int i = 0; i < static_cast<int>(segs.size()); ++i) {
    if (i == skip) continue;
    const Eigen::Vector2f e = segs[i].b - segs[i].a;
    const float den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-9f) continue;
    const Eigen::Vector2f w = segs[i].a - o;
    const float t = (w.x() * e.y() - w.y() * e.x()) / den;
    const float s = (w.x() * d.y() - w.y() * d.x()) / den;
    if (t <= 1e-4f || s < 0.0f || s > 1.0f) continue;
    if (!best || t < best->t) best = Hit{t, i};
  }
  return best;
}

}  // namespace refmap::slam::testing
