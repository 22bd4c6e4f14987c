#include "slam/occupancy_export.hpp"

#include <array>
#include <charconv>
#include <fstream>

namespace refmap::slam {

namespace {

bool known(const TsdCell* c) { return c != nullptr && c->weight > 0.0f; }

// Shortest round-trip decimal form, independent of the locale.
std::string number(double v) {
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return ec == std::errc() ? std::string(buf.data(), end) : std::string("0");
}

// A float of the map (resolution, origin) as the shortest plain decimal that reads back as the
// same float: 0.025f is "0.025", not the double 0.02500000037252903 nor 2.5e-02 (map_server and
// people read it).
std::string plain_decimal(float v) {
  std::array<char, 64> buf{};
  const auto [end, ec] =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed);
  return ec == std::errc() ? std::string(buf.data(), end) : std::string("0");
}

// The back of a surface's truncation band against free space that a beam carved past it
// (through a pane beside a wall, past a wall's end at a slant) is a sign change no beam met: on
// its positive side the field is at the truncation (no surface within a cell: a distance changes
// by at most `slope`, one cell over the truncation radius, per cell), and on its negative side
// the cell lies deeper behind a surface than the cell beyond it (by half a cell's slope or
// more), so the surface it belongs to is on the other side. Drawn occupied it is a phantom wall
// behind the real one. A wall's end (the cell beside it as deep) or a thin wall seen from both
// sides (a positive cell beyond) stays a surface.
bool band_back(const TsdCell& cell, const TsdCell& positive, const TsdCell* opposite, float slope) {
  return positive.tsd >= 1.0f - slope && known(opposite) && opposite->tsd < 0.0f &&
         opposite->tsd > cell.tsd + 0.5f * slope;
}

}  // namespace

OccupancyGrid to_occupancy(const TsdGrid& grid) {
  OccupancyGrid map;
  map.resolution = grid.cell_size();
  const CellBox box = grid.known_bounds();
  if (box.empty()) {
    map.origin = grid.origin();
    return map;
  }
  map.width = box.max_x - box.min_x + 1;
  map.height = box.max_y - box.min_y + 1;
  map.origin = grid.origin() +
               Eigen::Vector2f(static_cast<float>(box.min_x), static_cast<float>(box.min_y)) *
                   grid.cell_size();
  map.cells.assign(static_cast<std::size_t>(map.width) * static_cast<std::size_t>(map.height),
                   Occupancy::kUnknown);
  constexpr std::array<std::array<int, 2>, 4> kNeighbours{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
  const float slope = grid.cell_size() / grid.truncation();
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      const int ix = box.min_x + x, iy = box.min_y + y;
      const TsdCell* c = grid.cell(ix, iy);
      if (!known(c)) continue;
      Occupancy& o = map.cells[static_cast<std::size_t>(y * map.width + x)];
      if (c->tsd > 0.0f) {
        o = Occupancy::kFree;
        continue;
      }
      for (const auto& d : kNeighbours) {
        const TsdCell* nb = grid.cell(ix + d[0], iy + d[1]);
        if (known(nb) && nb->tsd > 0.0f &&
            !band_back(*c, *nb, grid.cell(ix - d[0], iy - d[1]), slope)) {
          o = Occupancy::kOccupied;
          break;
        }
      }
    }
  }
  return map;
}

std::string to_pgm(const OccupancyGrid& map) {
  std::string out =
      "P5\n" + std::to_string(map.width) + " " + std::to_string(map.height) + "\n255\n";
  const std::size_t header = out.size();
  out.resize(header + map.cells.size());
  for (int y = 0; y < map.height; ++y) {
    const int row = map.height - 1 - y;  // image rows run from the top (highest y)
    for (int x = 0; x < map.width; ++x) {
      const Occupancy o = map.at(x, y);
      const char v = o == Occupancy::kFree       ? static_cast<char>(254)
                     : o == Occupancy::kOccupied ? static_cast<char>(0)
                                                 : static_cast<char>(205);
      out[header + static_cast<std::size_t>(row * map.width + x)] = v;
    }
  }
  return out;
}

std::string to_map_yaml(const OccupancyGrid& map, std::string_view image_file) {
  std::string y;
  y += "image: " + std::string(image_file) + "\n";
  y += "resolution: " + plain_decimal(map.resolution) + "\n";
  y += "origin: [" + plain_decimal(map.origin.x()) + ", " + plain_decimal(map.origin.y()) +
       ", 0.0]\n";
  // trinary: each pixel is occupied (0), free (254) or unknown (205), by the thresholds below.
  y += "mode: trinary\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  return y;
}

std::string trajectory_json(std::span<const StampedPose> poses) {
  std::string j = "{\"poses\": [";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto& p = poses[i];
    j += i == 0 ? "\n  " : ",\n  ";
    j += "{\"time\": " + number(p.time) + ", \"x\": " + number(p.pose.x) +
         ", \"y\": " + number(p.pose.y) + ", \"yaw\": " + number(p.pose.yaw) + "}";
  }
  j += poses.empty() ? "]}\n" : "\n]}\n";
  return j;
}

bool write_text(const std::filesystem::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  return static_cast<bool>(out);
}

bool write_map(const OccupancyGrid& map, const std::filesystem::path& stem) {
  std::filesystem::path pgm = stem, yaml = stem;
  pgm += ".pgm";
  yaml += ".yaml";
  return write_text(pgm, to_pgm(map)) &&
         write_text(yaml, to_map_yaml(map, pgm.filename().string()));
}

}  // namespace refmap::slam
