#include "slam/sight_line.hpp"

#include <algorithm>
#include <cmath>

#include "slam/reflection.hpp"

namespace refmap::slam {

float sight_line_half_width(const SightLine& s, float length, float t, float beam_increment) {
  const float r = std::clamp(t, 0.0f, length);
  const float cone = length > 0.0f ? s.end_radius_m * r / length : 0.0f;
  return 0.5f * r * beam_increment + cone;
}

std::optional<float> sight_line_through(const SightLine& s, const Eigen::Vector2f& a,
                                        const Eigen::Vector2f& b,
                                        const SightCrossingOptions& options) {
  const Eigen::Vector2f d = s.to - s.from;
  const float length = d.norm();
  const float mirror_length = (b - a).norm();
  if (!(length > 0.0f) || !(mirror_length > 0.0f) || !s.from.allFinite() || !s.to.allFinite())
    return std::nullopt;
  // From in front of the line, to behind it: the sight line meets the line between them.
  const float side_from = signed_distance(s.from, a, b);
  const float side_to = signed_distance(s.to, a, b);
  if (side_from == 0.0f || side_from * side_to >= 0.0f || !(std::abs(side_to) > options.behind_m))
    return std::nullopt;
  const float t_line = length * side_from / (side_from - side_to);
  const Eigen::Vector2f u = d / length;
  const Eigen::Vector2f m = (b - a) / mirror_length;
  // Where it meets the line, along the segment lengthened by the margin: inside, it crossed.
  const float along = m.dot(s.from + t_line * u - a);
  const float lo = -options.segment_margin_m, hi = mirror_length + options.segment_margin_m;
  if (along >= lo && along <= hi) return t_line;
  // Outside: it went through if the nearer lengthened end lies within the beam's half-width.
  const Eigen::Vector2f end = a + (along < lo ? lo : hi) * m;
  const float t_end = std::clamp(u.dot(end - s.from), 0.0f, length);
  const float miss = (s.from + t_end * u - end).norm();
  if (miss <= sight_line_half_width(s, length, t_end, options.beam_increment)) return t_line;
  return std::nullopt;
}

}  // namespace refmap::slam
