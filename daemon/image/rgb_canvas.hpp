// An RGB raster to draw map pictures on: dots, lines and discs in pixel coordinates (column,
// row; row 0 at the top). Drawing outside the raster is clipped.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace refmap::daemon::image {

struct Rgb {
  std::uint8_t r, g, b;
  bool operator==(const Rgb&) const = default;
};

class RgbCanvas {
 public:
  // Draws on `rgb` (3 bytes a pixel, row-major), which must hold width * height pixels.
  RgbCanvas(int width, int height, std::span<std::uint8_t> rgb)
      : width_(width), height_(height), rgb_(rgb) {}

  int width() const { return width_; }
  int height() const { return height_; }
  void dot(long col, long row, Rgb c);
  Rgb at(long col, long row) const;  // black outside the raster
  // A line between pixel positions, `width` pixels wide (1 or 2), by DDA: one step per pixel of
  // the longer axis.
  void line(const Eigen::Vector2d& from, const Eigen::Vector2d& to, Rgb c, int width);
  void disc(const Eigen::Vector2d& centre, double radius, Rgb c);

 private:
  bool inside(long col, long row) const {
    return col >= 0 && row >= 0 && col < width_ && row < height_;
  }
  int width_, height_;
  std::span<std::uint8_t> rgb_;
};

}  // namespace refmap::daemon::image
