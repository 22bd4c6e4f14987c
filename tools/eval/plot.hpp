// refmap-eval --plot (issue 17): one picture of a 2D run against the scene's ground truth, in the
// scene frame (docs/eval.md, "Pictures"). Pure: the scored run in, RGB pixels out.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "daemon/image/rgb_canvas.hpp"
#include "tools/eval/alignment.hpp"
#include "tools/eval/map_metrics.hpp"
#include "tools/eval/object_eval.hpp"

namespace refmap::eval {

namespace image = daemon::image;

// What a scored run leaves to draw (evaluate_run fills it). Everything but the map is in the
// scene frame.
struct RunArtifacts {
  OccupancyMap map;
  Rigid2 scene_from_map;
  std::vector<TruthSegment> surfaces;  // every truth surface
  std::vector<UnmappedPart> unmapped;  // seen parts no occupied cell covers
  std::vector<FoundObject> found;
  // Per found object (same order): its length minus the truth's span when it lies on a truth
  // object of the scene (evaluate_objects' found_length_m - truth_span_m), else nothing.
  std::vector<std::optional<double>> found_length_err_m;
  std::vector<Eigen::Vector2d> estimated, reference;  // the aligned path and the true one
  double tolerance_m = 0.05;                          // of the phantom test (score_map)
};

// Colours, in drawing order. Background: the map's free space white, unknown gray. Truth
// surfaces as thin lines by category; occupied cells black where a truth surface lies within the
// tolerance, red where none does (phantoms); seen but unmapped truth thick orange; the found
// objects thick by kind, each labelled (object_label) in its colour on white; the true path
// magenta, the estimated one blue.
namespace plot_colour {
using image::Rgb;
inline constexpr Rgb kUnknown{205, 205, 205};
inline constexpr Rgb kFree{254, 254, 254};
inline constexpr Rgb kTruthWall{120, 200, 120};
inline constexpr Rgb kTruthBehindGlass{40, 130, 40};
inline constexpr Rgb kTruthMirror{190, 140, 255};
inline constexpr Rgb kTruthGlass{130, 225, 245};
inline constexpr Rgb kOccupied{0, 0, 0};
inline constexpr Rgb kPhantom{230, 0, 0};
inline constexpr Rgb kUnmapped{255, 140, 0};
inline constexpr Rgb kFoundMirror{120, 0, 200};
inline constexpr Rgb kFoundGlass{0, 140, 200};
inline constexpr Rgb kFoundOther{140, 90, 0};
inline constexpr Rgb kTruePath{230, 0, 200};
inline constexpr Rgb kEstimatedPath{0, 60, 255};
inline constexpr Rgb kLabelBackground{255, 255, 255};
}  // namespace plot_colour

struct Plot {
  int width = 0, height = 0;
  double resolution = 0.05;                              // m per pixel (the map's)
  Eigen::Vector2d lower_left = Eigen::Vector2d::Zero();  // scene frame, of the image
  std::vector<std::uint8_t> rgb;                         // row-major, row 0 at the top
  // Pixel position (column, row) of a scene point.
  Eigen::Vector2d pixel(const Eigen::Vector2d& scene) const;
};

// The picture at the map's resolution over the truth's and the map's extent (0.5 m margin).
Plot plot_run(const RunArtifacts& run);

// A found object's label: its kind and, when it lies on a truth object, its length error in
// whole centimetres ("mirror +2 cm", "glass -13 cm", "mirror 0 cm"); the kind alone otherwise.
std::string object_label(const std::string& kind, std::optional<double> length_err_m);
// Label text: 5 x 7 glyphs at twice their size (14 pixels tall, 0.7 m at 5 cm cells).
inline constexpr int kLabelScale = 2;

}  // namespace refmap::eval
