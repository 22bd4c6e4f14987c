// The bitmap font: each lit pixel of a glyph where its rows say, at scale, with its box.
#include "daemon/image/bitmap_font.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace refmap::daemon::image {
namespace {

constexpr Rgb kBlack{0, 0, 0}, kInk{200, 0, 0}, kPaper{255, 255, 255};

struct Raster {
  int width, height;
  std::vector<std::uint8_t> rgb;
  Raster(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w * h * 3), 0) {}
  RgbCanvas canvas() { return RgbCanvas(width, height, rgb); }
};

// The glyph's picture as text, '#' lit: read by eye against the row bits.
std::string drawn(const RgbCanvas& c, long col, long row, int w, int h, Rgb ink) {
  std::string out;
  for (long y = row; y < row + h; ++y) {
    for (long x = col; x < col + w; ++x) out += c.at(x, y) == ink ? '#' : '.';
    out += '\n';
  }
  return out;
}

TEST(BitmapFont, ADigitLightsExactlyItsRows) {
  Raster r(20, 12);
  RgbCanvas c = r.canvas();
  draw_text(c, 3, 2, "4", kInk);
  EXPECT_EQ(drawn(c, 3, 2, 5, 7, kInk),
            "...#.\n"
            "..##.\n"
            ".#.#.\n"
            "#..#.\n"
            "#####\n"
            "...#.\n"
            "...#.\n");
  // Nothing outside the glyph's cell.
  int lit = 0;
  for (long y = 0; y < 12; ++y)
    for (long x = 0; x < 20; ++x) lit += c.at(x, y) == kInk ? 1 : 0;
  EXPECT_EQ(lit, 14);  // 1 + 2 + 2 + 2 + 5 + 1 + 1
}

TEST(BitmapFont, ALabelAdvancesSixColumnsACharacter) {
  Raster r(40, 10);
  RgbCanvas c = r.canvas();
  draw_text(c, 1, 1, "+2 cm", kInk);
  EXPECT_EQ(text_width("+2 cm", 1), 29);
  // '+' in the first cell, its bar on the fourth row.
  EXPECT_EQ(drawn(c, 1, 1, 5, 7, kInk), ".....\n..#..\n..#..\n#####\n..#..\n..#..\n.....\n");
  // The space's cell (columns 13..17) stays blank; 'm' starts at column 1 + 4 * 6.
  std::string blank;
  for (int i = 0; i < 7; ++i) blank += "......\n";
  EXPECT_EQ(drawn(c, 13, 1, 6, 7, kInk), blank);
  EXPECT_EQ(drawn(c, 25, 1, 5, 7, kInk), ".....\n.....\n##.#.\n#.#.#\n#.#.#\n#...#\n#...#\n");
}

TEST(BitmapFont, ScaleTwoDoublesEveryPixelAndTheBoxFramesTheText) {
  Raster r(30, 24);
  RgbCanvas c = r.canvas();
  draw_text(c, 4, 4, ".", kInk, 2, kPaper);
  // '.' lights rows 5-6, columns 1-2 of its cell: at scale 2 rows 14..17, columns 6..9.
  for (long y = 4; y < 18; ++y) {
    for (long x = 4; x < 14; ++x) {
      const bool ink = y >= 14 && x >= 6 && x < 10;
      EXPECT_EQ(c.at(x, y), ink ? kInk : kPaper) << x << "," << y;
    }
  }
  // The box: one scale unit (2 px) around the 10 x 14 text, nothing beyond it.
  EXPECT_EQ(c.at(2, 2), kPaper);
  EXPECT_EQ(c.at(15, 19), kPaper);
  EXPECT_EQ(c.at(1, 2), kBlack);
  EXPECT_EQ(c.at(16, 19), kBlack);
  EXPECT_EQ(c.at(15, 20), kBlack);
}

TEST(BitmapFont, EveryLabelCharacterHasAGlyphAndOthersAreBlank) {
  for (const char ch : std::string("0123456789+-.? acefgiklmnorstuw")) EXPECT_TRUE(glyph(ch)) << ch;
  EXPECT_FALSE(glyph('Z'));
  Raster r(10, 10);
  RgbCanvas c = r.canvas();
  draw_text(c, 0, 0, "Z", kInk);
  for (long y = 0; y < 10; ++y)
    for (long x = 0; x < 10; ++x) EXPECT_EQ(c.at(x, y), kBlack);
}

TEST(BitmapFont, ClippedAtTheCanvasEdge) {
  Raster r(4, 4);
  RgbCanvas c = r.canvas();
  draw_text(c, -2, -3, "8", kInk, 1, kPaper);  // no write outside the raster
  EXPECT_EQ(c.at(0, 0), kInk);                 // glyph (2, 3): row 3 of '8' is .###.
  EXPECT_EQ(c.at(3, 3), kPaper);               // glyph (5, 6): the spacing column, inside the box
}

}  // namespace
}  // namespace refmap::daemon::image
