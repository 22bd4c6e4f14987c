#include "daemon/image/png.hpp"

#include <png.h>

namespace refmap::daemon::image {

namespace {

void append_to_string(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}

// libpng reports errors by longjmp: nothing with a destructor lives in this frame.
bool write_png(std::string* out, int width, int height, const std::uint8_t* pixels, int colour_type,
               std::size_t channels) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, out, append_to_string, nullptr);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               colour_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    png_write_row(
        png, pixels + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * channels);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

std::string encode(int width, int height, std::span<const std::uint8_t> pixels, int colour_type,
                   std::size_t channels) {
  if (width <= 0 || height <= 0 ||
      pixels.size() <
          static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * channels) {
    return {};
  }
  std::string out;
  if (!write_png(&out, width, height, pixels.data(), colour_type, channels)) return {};
  return out;
}

}  // namespace

std::string encode_gray_png(int width, int height, std::span<const std::uint8_t> pixels) {
  return encode(width, height, pixels, PNG_COLOR_TYPE_GRAY, 1);
}

std::string encode_rgb_png(int width, int height, std::span<const std::uint8_t> rgb) {
  return encode(width, height, rgb, PNG_COLOR_TYPE_RGB, 3);
}

}  // namespace refmap::daemon::image
