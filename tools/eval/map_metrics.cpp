#include "tools/eval/map_metrics.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "tools/eval/segment_distance.hpp"

namespace refmap::eval {
namespace {

// Reads one whitespace-separated token of a PGM header, skipping '#' comments.
std::string pgm_token(std::istream& in) {
  std::string token;
  while (in >> token) {
    if (token[0] != '#') return token;
    std::string rest;
    std::getline(in, rest);
  }
  throw std::runtime_error("unexpected end of PGM header");
}

}  // namespace

bool OccupancyMap::occupied(int x, int y_from_bottom) const {
  if (x < 0 || y_from_bottom < 0 || x >= width || y_from_bottom >= height) return false;
  const std::uint8_t p =
      pixels[static_cast<std::size_t>(height - 1 - y_from_bottom) * static_cast<std::size_t>(width) +
             static_cast<std::size_t>(x)];
  const double occ = negate ? p / 255.0 : (255.0 - p) / 255.0;
  return occ > occupied_thresh;
}

Eigen::Vector2d OccupancyMap::cell_centre(int x, int y_from_bottom) const {
  const double lx = (x + 0.5) * resolution, ly = (y_from_bottom + 0.5) * resolution;
  const double c = std::cos(origin_yaw), s = std::sin(origin_yaw);
  return origin + Eigen::Vector2d(c * lx - s * ly, s * lx + c * ly);
}

OccupancyMap read_occupancy_map(const std::string& yaml_path) {
  OccupancyMap map;
  std::string image;
  try {
    const YAML::Node y = YAML::LoadFile(yaml_path);
    image = y["image"].as<std::string>();
    map.resolution = y["resolution"].as<double>();
    const auto origin = y["origin"].as<std::vector<double>>();
    if (origin.size() != 3) throw std::runtime_error("origin must have 3 values");
    map.origin = {origin[0], origin[1]};
    map.origin_yaw = origin[2];
    if (y["occupied_thresh"]) map.occupied_thresh = y["occupied_thresh"].as<double>();
    if (y["negate"]) map.negate = y["negate"].as<int>() != 0;
  } catch (const std::exception& e) {
    throw std::runtime_error(yaml_path + ": " + e.what());
  }
  std::filesystem::path pgm = image;
  if (pgm.is_relative()) pgm = std::filesystem::path(yaml_path).parent_path() / pgm;
  std::ifstream in(pgm, std::ios::binary);
  if (!in) throw std::runtime_error(pgm.string() + ": cannot open");
  try {
    if (pgm_token(in) != "P5") throw std::runtime_error("not a binary PGM (P5)");
    map.width = std::stoi(pgm_token(in));
    map.height = std::stoi(pgm_token(in));
    if (std::stoi(pgm_token(in)) != 255) throw std::runtime_error("max value must be 255");
  } catch (const std::exception& e) {
    throw std::runtime_error(pgm.string() + ": " + e.what());
  }
  in.get();  // the single whitespace after the header
  map.pixels.resize(static_cast<std::size_t>(map.width) * static_cast<std::size_t>(map.height));
  in.read(reinterpret_cast<char*>(map.pixels.data()), static_cast<std::streamsize>(map.pixels.size()));
  if (in.gcount() != static_cast<std::streamsize>(map.pixels.size())) {
    throw std::runtime_error(pgm.string() + ": truncated pixel data");
  }
  return map;
}

MapScores score_map(const OccupancyMap& map, const Rigid2& scene_from_map,
                    std::span<const TruthSegment> truth, double tolerance) {
  MapScores scores;
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      if (!map.occupied(x, y)) continue;
      ++scores.occupied_cells;
      const Eigen::Vector2d p = scene_from_map.apply(map.cell_centre(x, y));
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& seg : truth) nearest = std::min(nearest, point_segment_distance(p, seg.a, seg.b));
      if (nearest > tolerance) ++scores.phantom_cells;
    }
  }
  if (scores.occupied_cells > 0) {
    scores.phantom_fraction =
        static_cast<double>(scores.phantom_cells) / static_cast<double>(scores.occupied_cells);
  }

  // Coverage: sample each truth segment densely, look for an occupied cell near each sample.
  const Rigid2 map_from_scene = scene_from_map.inverse();
  const double c = std::cos(-map.origin_yaw), s = std::sin(-map.origin_yaw);
  const int reach = static_cast<int>(std::ceil(tolerance / map.resolution)) + 1;
  auto covered = [&](const Eigen::Vector2d& scene_point) {
    const Eigen::Vector2d m = map_from_scene.apply(scene_point) - map.origin;
    const double gx = (c * m.x() - s * m.y()) / map.resolution;
    const double gy = (s * m.x() + c * m.y()) / map.resolution;
    const int cx = static_cast<int>(std::floor(gx)), cy = static_cast<int>(std::floor(gy));
    for (int y = cy - reach; y <= cy + reach; ++y)
      for (int x = cx - reach; x <= cx + reach; ++x)
        if (map.occupied(x, y) &&
            (scene_from_map.apply(map.cell_centre(x, y)) - scene_point).norm() <= tolerance)
          return true;
    return false;
  };
  struct Sum { double covered = 0, length = 0; };
  Sum sums[4];
  Sum seen_sums[4];
  const double step = std::min(0.01, map.resolution / 2);
  for (const auto& seg : truth) {
    const double length = (seg.b - seg.a).norm();
    const int samples = std::max(1, static_cast<int>(std::ceil(length / step)));
    const double sample_length = length / samples;
    int hits = 0;
    SeenScore seen_score;
    std::size_t part = 0;         // the first seen part not wholly before the sample
    int unmapped_from = -1;       // first sample of the current seen but unmapped run
    auto close_unmapped = [&](int end) {
      if (unmapped_from < 0) return;
      const Eigen::Vector2d dir = (seg.b - seg.a) / std::max(length, 1e-12);
      scores.unmapped_seen.push_back({seg.id, seg.category, seg.a + unmapped_from * sample_length * dir,
                                      seg.a + end * sample_length * dir});
      unmapped_from = -1;
    };
    for (int i = 0; i < samples; ++i) {
      const double t = (i + 0.5) / samples;
      const bool hit = covered(seg.a + t * (seg.b - seg.a));
      hits += hit ? 1 : 0;
      if (!seg.seen) continue;
      const double at = t * length;
      while (part < seg.seen->size() && (*seg.seen)[part].to < at) ++part;
      const bool seen = part < seg.seen->size() && (*seg.seen)[part].from <= at;
      if (seen) {
        seen_score.seen_length += sample_length;
        if (hit) seen_score.covered_length += sample_length;
      }
      if (seen && !hit) {
        if (unmapped_from < 0) unmapped_from = i;
      } else {
        close_unmapped(i);
      }
    }
    close_unmapped(samples);
    const double fraction = static_cast<double>(hits) / samples;
    scores.per_object.emplace_back(seg.id, fraction);
    scores.per_segment_seen.push_back(seen_score);
    Sum& sum = sums[static_cast<int>(seg.category)];
    sum.covered += fraction * length;
    sum.length += length;
    Sum& seen_sum = seen_sums[static_cast<int>(seg.category)];
    seen_sum.covered += seen_score.covered_length;
    seen_sum.length += seen_score.seen_length;
  }
  auto ratio = [](const Sum& sum) -> std::optional<double> {
    if (sum.length <= 0) return std::nullopt;
    return sum.covered / sum.length;
  };
  scores.mirror = ratio(sums[static_cast<int>(SurfaceCategory::Mirror)]);
  scores.glass = ratio(sums[static_cast<int>(SurfaceCategory::Glass)]);
  scores.behind_glass = ratio(sums[static_cast<int>(SurfaceCategory::BehindGlass)]);
  scores.walls = ratio(sums[static_cast<int>(SurfaceCategory::Wall)]);
  scores.seen.mirror = ratio(seen_sums[static_cast<int>(SurfaceCategory::Mirror)]);
  scores.seen.glass = ratio(seen_sums[static_cast<int>(SurfaceCategory::Glass)]);
  scores.seen.behind_glass = ratio(seen_sums[static_cast<int>(SurfaceCategory::BehindGlass)]);
  scores.seen.walls = ratio(seen_sums[static_cast<int>(SurfaceCategory::Wall)]);
  return scores;
}

}  // namespace refmap::eval
