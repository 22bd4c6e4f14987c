#include "daemon/image/rgb_canvas.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::daemon::image {

void RgbCanvas::dot(long col, long row, Rgb c) {
  if (!inside(col, row)) return;
  const std::size_t i = (static_cast<std::size_t>(row) * static_cast<std::size_t>(width_) +
                         static_cast<std::size_t>(col)) *
                        3;
  rgb_[i] = c.r;
  rgb_[i + 1] = c.g;
  rgb_[i + 2] = c.b;
}

Rgb RgbCanvas::at(long col, long row) const {
  if (!inside(col, row)) return {0, 0, 0};
  const std::size_t i = (static_cast<std::size_t>(row) * static_cast<std::size_t>(width_) +
                         static_cast<std::size_t>(col)) *
                        3;
  return {rgb_[i], rgb_[i + 1], rgb_[i + 2]};
}

void RgbCanvas::line(const Eigen::Vector2d& from, const Eigen::Vector2d& to, Rgb c, int width) {
  const Eigen::Vector2d d = to - from;
  const double steps = std::ceil(std::max(std::abs(d.x()), std::abs(d.y())));
  const bool steep = std::abs(d.y()) > std::abs(d.x());
  for (double s = 0; s <= steps; ++s) {
    const Eigen::Vector2d p = steps > 0 ? from + d * (s / steps) : from;
    const long col = std::lround(std::floor(p.x())), row = std::lround(std::floor(p.y()));
    dot(col, row, c);
    if (width > 1) steep ? dot(col + 1, row, c) : dot(col, row + 1, c);
  }
}

void RgbCanvas::disc(const Eigen::Vector2d& centre, double radius, Rgb c) {
  const long r = std::lround(std::ceil(radius));
  for (long dy = -r; dy <= r; ++dy) {
    for (long dx = -r; dx <= r; ++dx) {
      if (static_cast<double>(dx * dx + dy * dy) > radius * radius) continue;
      dot(std::lround(std::floor(centre.x())) + dx, std::lround(std::floor(centre.y())) + dy, c);
    }
  }
}

}  // namespace refmap::daemon::image
