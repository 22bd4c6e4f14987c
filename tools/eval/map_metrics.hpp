// Map measures against ground truth (refmap-eval): phantom fraction and coverage per object.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tools/eval/alignment.hpp"

namespace refmap::eval {

// An occupancy grid as read back from map.pgm + map.yaml (map_server conventions: row 0 of the
// image is the top, i.e. the largest y; origin is the world pose of the lower-left pixel).
struct OccupancyMap {
  int width = 0, height = 0;
  double resolution = 0.05;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double origin_yaw = 0.0;
  std::vector<std::uint8_t> pixels;  // PGM values, row-major from the top row
  double occupied_thresh = 0.65;
  bool negate = false;

  bool occupied(int x, int y_from_bottom) const;
  // Map-frame centre of cell (x, y counted from the bottom row).
  Eigen::Vector2d cell_centre(int x, int y_from_bottom) const;
};

// Reads map.yaml and the PGM it names; throws std::runtime_error with the file and reason.
OccupancyMap read_occupancy_map(const std::string& yaml_path);

enum class SurfaceCategory { Mirror, Glass, BehindGlass, Wall };

// A stretch along a segment or polyline: [from, to] in metres.
struct ArcInterval {
  double from = 0.0;
  double to = 0.0;
};

struct TruthSegment {
  int id = 0;
  Eigen::Vector2d a, b;
  SurfaceCategory category = SurfaceCategory::Wall;
  // The parts of it the scanner saw, sorted, in metres from `a` (truth_reader.hpp); nullopt
  // where the truth does not say (older truth files): such a segment has no seen coverage.
  std::optional<std::vector<ArcInterval>> seen = std::nullopt;
};

// A seen part of a truth segment with no occupied cell within the tolerance (scene frame).
struct UnmappedPart {
  int id = 0;  // truth index
  SurfaceCategory category = SurfaceCategory::Wall;
  Eigen::Vector2d a, b;
};

// Coverage of one category's surfaces; nullopt where the scene has none (or none seen).
struct CategoryCoverage {
  std::optional<double> mirror, glass, behind_glass, walls;
};

struct SeenScore {
  double seen_length = 0.0;     // m of the segment the scanner saw (0 when unknown)
  double covered_length = 0.0;  // m of those with an occupied cell within the tolerance
};

struct MapScores {
  std::size_t occupied_cells = 0;
  std::size_t phantom_cells = 0;
  double phantom_fraction = 0.0;
  // Fraction of each category's length with an occupied cell within the tolerance; nullopt where
  // the scene has no such surface.
  std::optional<double> mirror, glass, behind_glass, walls;
  std::vector<std::pair<int, double>> per_object;  // truth id, coverage (one per segment)
  // The same over the seen parts only (segments whose `seen` is known), per category and per
  // segment (parallel to the input), and the seen parts left unmapped.
  CategoryCoverage seen;
  std::vector<SeenScore> per_segment_seen;
  std::vector<UnmappedPart> unmapped_seen;
};

// tolerance: 5 cm in the issue. Every truth segment counts as a real surface for phantoms.
MapScores score_map(const OccupancyMap& map, const Rigid2& scene_from_map,
                    std::span<const TruthSegment> truth, double tolerance_m = 0.05);

}  // namespace refmap::eval
