// The WebSocket's map frames (docs/api.md): bytes a client receives per map update, whole PNG
// against changed tiles (map=tiles), and the server's time to find and encode the tiles.
// A synthetic building of walls on a 5 cm grid; each update changes what a robot sees around it
// (a 3 m window) and, in the growing case, adds 1 m of newly explored map to the east.
#include <benchmark/benchmark.h>

#include <random>

#include "daemon/http/map_tiles.hpp"

namespace {

using refmap::daemon::http::MapEncodings;
using refmap::daemon::http::MapTileTracker;
using O = refmap::slam::Occupancy;

constexpr float kResolution = 0.05f;
constexpr int kWindow = 60;  // cells: 3 m around the robot
constexpr int kGrowth = 20;  // cells: 1 m explored per update

// Rooms of 4 m with 5 cm walls, free inside, with what makes a real map's PNG larger than a
// drawing's: walls a cell off here and there, and unseen cells (furniture shadows) scattered in
// the rooms. The state of a cell follows from its world cell alone.
O building_cell(int x, int y) {
  const std::uint32_t h =
      (static_cast<std::uint32_t>(x) * 73856093u) ^ (static_cast<std::uint32_t>(y) * 19349663u);
  const int jitter = static_cast<int>((h >> 8) % 3) - 1;
  const bool wall = (x + jitter) % 80 == 0 || (y + jitter) % 80 == 0;
  const bool door =
      (x % 80 < 2 && y % 80 > 30 && y % 80 < 50) || (y % 80 < 2 && x % 80 > 30 && x % 80 < 50);
  if (wall && !door) return O::kOccupied;
  return (h >> 4) % 16 == 0 ? O::kUnknown : O::kFree;
}

std::shared_ptr<refmap::pipeline::MapSnapshot> building(int width, int height,
                                                        std::uint64_t version) {
  auto s = std::make_shared<refmap::pipeline::MapSnapshot>();
  s->version = version;
  s->grid.width = width;
  s->grid.height = height;
  s->grid.resolution = kResolution;
  s->grid.cells.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      s->grid.cells[static_cast<std::size_t>(y) * width + x] = building_cell(x, y);
  return s;
}

// Args: map side in cells, growing (0/1).
void BM_MapUpdateFrames(benchmark::State& state) {
  const int side = static_cast<int>(state.range(0));
  const bool growing = state.range(1) != 0;
  std::mt19937 rng(7);
  MapTileTracker tiles;
  auto snapshot = building(side, side, 1);
  MapEncodings first(snapshot);
  tiles.observe(first);
  std::uint64_t version = 1;
  double full_bytes = 0, tile_bytes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto next = std::make_shared<refmap::pipeline::MapSnapshot>(*snapshot);
    next->version = ++version;
    auto& g = next->grid;
    if (growing) {  // 1 m more to the east
      refmap::slam::OccupancyGrid wider = g;
      wider.width = g.width + kGrowth;
      wider.cells.assign(static_cast<std::size_t>(wider.width) * static_cast<std::size_t>(g.height),
                         O::kUnknown);
      for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < wider.width; ++x)
          wider.cells[static_cast<std::size_t>(y) * wider.width + x] =
              x < g.width ? g.cells[static_cast<std::size_t>(y) * g.width + x]
                          : building_cell(x, y);
      g = std::move(wider);
    }
    // What the robot sees anew: a few hundred cells of a 3 m window change state.
    std::uniform_int_distribution<int> wx(0, g.width - kWindow), wy(0, g.height - kWindow),
        d(0, kWindow - 1);
    const int x0 = wx(rng), y0 = wy(rng);
    for (int i = 0; i < 300; ++i) {
      auto& c = g.cells[static_cast<std::size_t>(y0 + d(rng)) * g.width + x0 + d(rng)];
      c = c == O::kFree ? O::kUnknown : O::kFree;
    }
    MapEncodings map(next);
    const std::size_t whole = map.live_frame()->size();
    state.ResumeTiming();
    tiles.observe(map);
    const auto frame = tiles.frame_since(version - 1);
    state.PauseTiming();
    full_bytes += static_cast<double>(whole);
    tile_bytes += static_cast<double>(frame->size());
    snapshot = std::move(next);
    state.ResumeTiming();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["full_frame_kB"] = full_bytes / n / 1000.0;
  state.counters["tiles_frame_kB"] = tile_bytes / n / 1000.0;
  state.counters["map_px"] = static_cast<double>(snapshot->grid.width) * snapshot->grid.height;
}
BENCHMARK(BM_MapUpdateFrames)
    ->ArgsProduct({{400, 2000}, {0, 1}})
    ->ArgNames({"side", "growing"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
