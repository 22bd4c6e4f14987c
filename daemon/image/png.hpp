// 8-bit PNG encoding (libpng) of row-major pixels, first row at the top of the image.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace refmap::daemon::image {

// Grayscale, one byte a pixel. Empty on failure (also for width or height 0, which PNG cannot
// express).
std::string encode_gray_png(int width, int height, std::span<const std::uint8_t> pixels);
// RGB, three bytes a pixel; empty on failure.
std::string encode_rgb_png(int width, int height, std::span<const std::uint8_t> rgb);

}  // namespace refmap::daemon::image
