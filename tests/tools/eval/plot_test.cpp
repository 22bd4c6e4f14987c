// refmap-eval --plot: the picture's pixels where the geometry says they must be.
#include "tools/eval/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace refmap::eval {
namespace {

namespace colour = plot_colour;
using image::Rgb;

constexpr double kRes = 0.05;

// A 2 m x 2 m map (40 x 40 cells), all free but an unknown strip x < 0.25 m; occupied: the wall
// cells along y = 1.0 for x in [0.5, 1.5) and one cell at (1.525, 0.525) far from any truth.
OccupancyMap small_map() {
  OccupancyMap m;
  m.width = m.height = 40;
  m.resolution = kRes;
  m.pixels.assign(40 * 40, 254);
  const auto set = [&](int x, int y_from_bottom, std::uint8_t v) {
    m.pixels[static_cast<std::size_t>(39 - y_from_bottom) * 40 + static_cast<std::size_t>(x)] = v;
  };
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 5; ++x) set(x, y, 205);
  for (int x = 10; x < 30; ++x) set(x, 20, 0);  // centres y = 1.025
  set(30, 10, 0);                               // the phantom, centre (1.525, 0.525)
  return m;
}

Rgb pixel_at(const Plot& plot, const Eigen::Vector2d& scene) {
  const Eigen::Vector2d p = plot.pixel(scene);
  const long col = std::lround(std::floor(p.x())), row = std::lround(std::floor(p.y()));
  const std::size_t i = (static_cast<std::size_t>(row) * static_cast<std::size_t>(plot.width) +
                         static_cast<std::size_t>(col)) *
                        3;
  return {plot.rgb[i], plot.rgb[i + 1], plot.rgb[i + 2]};
}

RunArtifacts small_run(const Rigid2& scene_from_map) {
  RunArtifacts run;
  run.map = small_map();
  run.scene_from_map = scene_from_map;
  const auto scene = [&](double x, double y) { return scene_from_map.apply({x, y}); };
  run.surfaces = {{0, scene(0.5, 1.025), scene(1.5, 1.025), SurfaceCategory::Wall, std::nullopt},
                  {1, scene(0.5, 1.8), scene(1.5, 1.8), SurfaceCategory::Mirror, std::nullopt}};
  run.unmapped = {{1, SurfaceCategory::Mirror, scene(0.5, 1.8), scene(1.0, 1.8)}};
  run.found = {{"m1", "mirror", scene(0.5, 0.3), scene(1.5, 0.3)}};
  run.reference = {scene(0.4, 0.6), scene(1.6, 0.6)};
  run.estimated = {scene(0.4, 0.7), scene(1.6, 0.7)};
  return run;
}

void expect_layers(const Rigid2& scene_from_map) {
  const RunArtifacts run = small_run(scene_from_map);
  const Plot plot = plot_run(run);
  const auto at = [&](double x, double y) { return pixel_at(plot, scene_from_map.apply({x, y})); };
  EXPECT_EQ(at(1.0125, 1.025), colour::kOccupied);  // a wall cell on its truth surface
  EXPECT_EQ(at(1.525, 0.525), colour::kPhantom);    // occupied, no truth within 5 cm
  EXPECT_EQ(at(0.1, 1.4), colour::kUnknown);        // the unknown strip
  EXPECT_EQ(at(1.0, 1.4), colour::kFree);
  EXPECT_EQ(at(1.3, 1.8), colour::kTruthMirror);  // the mapped part of the mirror's truth
  EXPECT_EQ(at(0.7, 1.8), colour::kUnmapped);     // its seen but unmapped part
  EXPECT_EQ(at(1.0, 0.3), colour::kFoundMirror);
  EXPECT_EQ(at(1.0, 0.6), colour::kTruePath);
  EXPECT_EQ(at(1.0, 0.7), colour::kEstimatedPath);
}

TEST(Plot, EachLayerLandsWhereTheGeometrySays) { expect_layers(Rigid2{}); }

// The map drawn through the alignment: the same cells in a scene turned by 90 degrees and moved.
TEST(Plot, TheMapIsDrawnThroughTheAlignment) {
  expect_layers(Rigid2{std::numbers::pi / 2, Eigen::Vector2d(3.0, -1.0)});
}

TEST(Plot, CoversTheTruthAndTheMapWithAMargin) {
  const Plot plot = plot_run(small_run(Rigid2{}));
  EXPECT_DOUBLE_EQ(plot.resolution, kRes);
  // The map spans [0, 2] m and the truth lies inside: 0.5 m margin each side, 60 pixels.
  EXPECT_NEAR(plot.lower_left.x(), -0.5, 1e-9);
  EXPECT_NEAR(plot.lower_left.y(), -0.5, 1e-9);
  EXPECT_EQ(plot.width, 60);
  EXPECT_EQ(plot.height, 60);
  EXPECT_EQ(plot.rgb.size(), static_cast<std::size_t>(plot.width) * plot.height * 3);
}

}  // namespace
}  // namespace refmap::eval

namespace refmap::eval {
namespace {

TEST(ObjectLabel, KindAndSignedLengthErrorInWholeCentimetres) {
  EXPECT_EQ(object_label("mirror", 0.02), "mirror +2 cm");
  EXPECT_EQ(object_label("glass", -0.134), "glass -13 cm");
  EXPECT_EQ(object_label("mirror", 0.004), "mirror 0 cm");
  EXPECT_EQ(object_label("unknown", std::nullopt), "unknown");  // on no truth object
}

// A 10 m x 4 m wall box (220 x 100 pixels with the margin) and a found mirror from (2, 2) to
// (4, 2): its middle is pixel (70, 50), its label's top-left 3 scale units down and right.
TEST(Plot, FoundObjectsCarryTheirLabelBesideTheirMiddle) {
  RunArtifacts run;
  run.surfaces = {{0, {0.0, 0.0}, {10.0, 0.0}, SurfaceCategory::Wall, std::nullopt},
                  {1, {0.0, 4.0}, {10.0, 4.0}, SurfaceCategory::Wall, std::nullopt}};
  run.found = {{"1", "mirror", {2.0, 2.0}, {4.0, 2.0}}};
  run.found_length_err_m = {0.02};
  const Plot plot = plot_run(run);
  ASSERT_EQ(plot.width, 220);
  ASSERT_EQ(plot.height, 100);
  const auto at = [&](long col, long row) {
    const std::size_t i = (static_cast<std::size_t>(row) * 220 + static_cast<std::size_t>(col)) * 3;
    return Rgb{plot.rgb[i], plot.rgb[i + 1], plot.rgb[i + 2]};
  };
  constexpr long kCol = 76, kRow = 56;  // 70 + 3 * 2, 50 + 3 * 2
  // "mirror +2 cm": 12 cells of 6 x 2 columns. The 'm' (rows 2-6: ##.#., #.#.#, #.#.#, #...#,
  // #...#) in the mirror's colour on white.
  const char* m_rows[] = {".....", ".....", "##.#.", "#.#.#", "#.#.#", "#...#", "#...#"};
  for (int gy = 0; gy < 7; ++gy) {
    for (int gx = 0; gx < 5; ++gx) {
      const Rgb want = m_rows[gy][gx] == '#' ? colour::kFoundMirror : colour::kLabelBackground;
      for (int s = 0; s < 4; ++s) {
        EXPECT_EQ(at(kCol + gx * 2 + s % 2, kRow + gy * 2 + s / 2), want) << gx << "," << gy;
      }
    }
  }
  // The '+' (cell 7): its bar across row 3 (pixel rows 62, 63), all five columns.
  for (long x = kCol + 7 * 12; x < kCol + 7 * 12 + 10; ++x) {
    EXPECT_EQ(at(x, kRow + 6), colour::kFoundMirror) << x;
    EXPECT_EQ(at(x, kRow + 7), colour::kFoundMirror) << x;
  }
  // The white box: 2 pixels around the 142 x 14 text, the picture's unknown gray outside it.
  EXPECT_EQ(at(kCol - 2, kRow - 2), colour::kLabelBackground);
  EXPECT_EQ(at(kCol + 142 + 1, kRow + 14 + 1), colour::kLabelBackground);
  EXPECT_EQ(at(kCol - 3, kRow - 2), colour::kUnknown);
  EXPECT_EQ(at(kCol + 142 + 2, kRow + 14 + 1), colour::kUnknown);
  // The object itself still drawn under its middle.
  EXPECT_EQ(at(60, 50), colour::kFoundMirror);
}

}  // namespace
}  // namespace refmap::eval
