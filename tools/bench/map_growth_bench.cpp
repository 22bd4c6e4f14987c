// Memory and per-scan time of the 2D TSD-SLAM against the explored area (issue 14): a synthetic
// building of N x N blocks of 17 m x 17 m between 3 m corridors (20 m pitch, 20 N + 3 m a side,
// up to 203 m x 203 m), 1081-beam scans ray-traced from poses on a serpentine through every
// corridor row, 25 cm a scan, the turns 6 degrees a scan. The full per-scan path
// (TsdSlam2d::process: raycast, registration, push) is timed per scan; the map's bytes and explored
// extent are read at the end. Counters: scans, extent_m2, map_MiB, bytes_per_m2, median_us / p99_us
// per scan, rejected.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "slam/tsd_slam2d.hpp"
#include "tools/bench/wall_scene.hpp"

namespace {

using refmap::bench::percentile;
using refmap::bench::Wall;
using refmap::slam::BeamGeometry;
using refmap::slam::Pose2;

constexpr double kPitch = 20.0, kCorridor = 3.0;

// Corridor k's centre line (x or y).
double corridor(int k) { return 0.5 * kCorridor + kPitch * k; }

std::vector<Wall> building(int n) {
  const double side = kPitch * n + kCorridor;
  std::vector<Wall> w{{{0, 0}, {side, 0}},
                      {{side, 0}, {side, side}},
                      {{side, side}, {0, side}},
                      {{0, side}, {0, 0}}};
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double x0 = kCorridor + kPitch * i, y0 = kCorridor + kPitch * j;
      const double x1 = x0 + kPitch - kCorridor, y1 = y0 + kPitch - kCorridor;
      w.push_back({{x0, y0}, {x1, y0}});
      w.push_back({{x1, y0}, {x1, y1}});
      w.push_back({{x1, y1}, {x0, y1}});
      w.push_back({{x0, y1}, {x0, y0}});
    }
  }
  return w;
}

// Along every corridor row, up the end corridor to the next row, turning in place at corners.
std::vector<Pose2> serpentine(int n) {
  std::vector<Pose2> poses;
  const auto leg = [&](double x0, double y0, double x1, double y1, double yaw) {
    const int steps = static_cast<int>(std::lround(std::hypot(x1 - x0, y1 - y0) / 0.25));
    for (int k = 0; k < steps; ++k) {
      const double f = static_cast<double>(k) / steps;
      poses.push_back({x0 + (x1 - x0) * f, y0 + (y1 - y0) * f, yaw});
    }
  };
  const auto turn = [&](double x, double y, double from, double to) {
    for (int k = 1; k <= 15; ++k) poses.push_back({x, y, from + (to - from) * k / 15.0});
  };
  const double half_pi = std::numbers::pi / 2.0;
  for (int row = 0; row <= n; ++row) {
    const bool east = row % 2 == 0;
    const double y = corridor(row), xa = corridor(east ? 0 : n), xb = corridor(east ? n : 0);
    const double yaw = east ? 0.0 : std::numbers::pi;
    if (row > 0) turn(xa, y, half_pi, east ? 0.0 : std::numbers::pi);
    leg(xa, y, xb, y, yaw);
    if (row == n) break;
    turn(xb, y, yaw, half_pi);
    leg(xb, y, xb, corridor(row + 1), half_pi);
  }
  return poses;
}

std::vector<Eigen::Vector2f> scan(const std::vector<Wall>& walls, const Pose2& pose,
                                  const BeamGeometry& beams, std::vector<const Wall*>& near) {
  // Only walls within range can be hit: a box test keeps the tracing cost per scan constant.
  near.clear();
  const double r = beams.max_range;
  for (const Wall& w : walls) {
    if (std::max(w.a.x(), w.b.x()) < pose.x - r || std::min(w.a.x(), w.b.x()) > pose.x + r ||
        std::max(w.a.y(), w.b.y()) < pose.y - r || std::min(w.a.y(), w.b.y()) > pose.y + r) {
      continue;
    }
    near.push_back(&w);
  }
  return refmap::bench::trace_scan(near, pose, beams);
}

// This thread's CPU time (us): on a shared machine wall time per scan measures the neighbours.
double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

void BM_MapGrowth(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Wall> walls = building(n);
  const std::vector<Pose2> path = serpentine(n);
  const BeamGeometry beams;
  std::vector<const Wall*> near;
  std::vector<std::vector<Eigen::Vector2f>> scans;
  scans.reserve(path.size());
  // The robot starts at the first pose: scans in its frame, poses relative to it.
  for (const Pose2& p : path) scans.push_back(scan(walls, p, beams, near));
  for (auto _ : state) {
    refmap::slam::TsdSlam2d slam(refmap::slam::TsdSlam2dOptions{}, beams);
    std::vector<double> us, cpu_us;
    us.reserve(scans.size());
    cpu_us.reserve(scans.size());
    for (const auto& s : scans) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_us();
      slam.process(s);
      cpu_us.push_back(thread_cpu_us() - c0);
      us.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    const refmap::slam::TsdGrid& map = slam.map();
    const auto e = map.explored_extent_m().value_or(std::array<float, 4>{});
    const double area = static_cast<double>(e[2] - e[0]) * static_cast<double>(e[3] - e[1]);
    state.counters["side_m"] = kPitch * n + kCorridor;
    state.counters["scans"] = static_cast<double>(scans.size());
    state.counters["extent_m2"] = area;
    state.counters["map_MiB"] = static_cast<double>(map.memory_bytes()) / (1024.0 * 1024.0);
    state.counters["bytes_per_m2"] =
        area > 0.0 ? static_cast<double>(map.memory_bytes()) / area : 0.0;
    state.counters["tiles"] = static_cast<double>(map.allocated_tiles());
    state.counters["median_us"] = percentile(us, 0.5);
    state.counters["p99_us"] = percentile(us, 0.99);
    state.counters["cpu_median_us"] = percentile(cpu_us, 0.5);
    state.counters["cpu_p99_us"] = percentile(cpu_us, 0.99);
    state.counters["rejected"] = static_cast<double>(slam.rejected());
    state.counters["refused_cells"] = static_cast<double>(map.refused_cells());
  }
}

BENCHMARK(BM_MapGrowth)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(7)
    ->Arg(10)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
