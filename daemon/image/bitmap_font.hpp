// A tiny 5 x 7 bitmap font of refmap's own (issue 17: the object labels of refmap-eval --plot):
// digits, '+', '-', '.', '?', space and the lower-case letters of the labels ("mirror", "glass",
// "unknown", "metal", "cm", "false"). Each glyph cell is 6 x 8 pixels (one column and one row of
// spacing) times the scale. A character it lacks is drawn as a blank cell.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "daemon/image/rgb_canvas.hpp"

namespace refmap::daemon::image {

inline constexpr int kGlyphWidth = 5, kGlyphHeight = 7;

// The glyph's rows, top first; bit 4 is the leftmost column. Nothing for a missing character.
std::optional<std::array<std::uint8_t, kGlyphHeight>> glyph(char c);

// Pixels of `text` at `scale`: the advance of every character, less the trailing space column.
int text_width(std::string_view text, int scale);
inline int text_height(int scale) { return kGlyphHeight * scale; }

// Draws `text` with its top-left at (col, row); with `background`, over a box of that colour one
// scale unit larger on every side (legible on any map). Clipped to the canvas.
void draw_text(RgbCanvas& canvas, long col, long row, std::string_view text, Rgb colour,
               int scale = 1, std::optional<Rgb> background = std::nullopt);

}  // namespace refmap::daemon::image
