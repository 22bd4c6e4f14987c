#include "pipeline/prefilter2d.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "pipeline/sector.hpp"
#include "pipeline/splitmix64.hpp"

namespace refmap::pipeline {

namespace {

constexpr float kNoLine = std::numeric_limits<float>::infinity();

bool in_range(float range_m, float range_min_m, float range_max_m) {
  return range_m >= range_min_m && range_m <= range_max_m;  // false for NaN
}

Eigen::Vector2f beam_direction(const MaskedScan& scan, int beam) {
  const float angle = scan.beam_angle(beam);
  return {std::cos(angle), std::sin(angle)};
}


// Step 1 (Algorithm 9 line 2): per beam the echoes inside [d_min, d_max], nearest first.
void receive_scan(const LaserScan& scan, float range_min_m, float range_max_m, MaskedScan& out) {
  copy_scan_header(scan, out);
  for (int b = 0; b < out.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    const int reported = std::min<int>(scan.echo_count[beam], kMaxEchoesPerBeam);
    auto& echoes = out.echoes[beam];
    int count = 0;
    for (int e = 0; e < reported; ++e) {
      const EchoReturn& echo = scan.echoes[beam][static_cast<std::size_t>(e)];
      if (!in_range(echo.range_m, range_min_m, range_max_m)) continue;
      echoes[static_cast<std::size_t>(count++)] =
          MaskedEcho{echo.range_m, echo.intensity, EchoLabel::kValid, static_cast<std::uint8_t>(e)};
    }
    std::sort(echoes.begin(), echoes.begin() + count,
              [](const MaskedEcho& a, const MaskedEcho& c) { return a.range_m < c.range_m; });
    out.echo_count[beam] = static_cast<std::uint8_t>(count);
  }
}

// Step 2 (Algorithm 9 line 3, eq. 6.1): removeSparsePoints(). Neighbours are looked up among
// all echoes of the adjacent beams, whatever their label, so the result is order-independent.
void remove_sparse_points(const PrefilterOptions& options, MaskedScan& scan) {
  if (options.sparse_window_beams == 0) return;
  const float gap_per_m_per_beam =
      std::abs(scan.angle_increment_rad) * std::tan(options.jump_max_incidence_rad);
  for (int b = 0; b < scan.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    for (int e = 0; e < scan.echo_count[beam]; ++e) {
      MaskedEcho& echo = scan.echoes[beam][static_cast<std::size_t>(e)];
      int neighbours = 0;
      for (int k = 1; k <= options.sparse_window_beams; ++k) {
        const float eps_jump =
            options.jump_min_m + static_cast<float>(k) * echo.range_m * gap_per_m_per_beam;
        for (const int n : {b - k, b + k}) {
          if (n < 0 || n >= scan.beam_count) continue;
          const auto& other = scan.echoes[static_cast<std::size_t>(n)];
          for (int o = 0; o < scan.echo_count[static_cast<std::size_t>(n)]; ++o) {
            neighbours +=
                std::abs(other[static_cast<std::size_t>(o)].range_m - echo.range_m) <= eps_jump;
          }
        }
      }
      if (neighbours < options.sparse_min_neighbours) echo.label = EchoLabel::kInvalid;
    }
  }
}

// Step 2b (refmap): mixed pixels. A beam whose footprint straddles an edge returns one echo
// somewhere between the two surfaces: its range lies between its neighbours' with a gap of more
// than mixed_pixel_m to each, and neither side's surface, extrapolated linearly over two beams,
// reaches it. A wall at grazing incidence has large steps too, but extrapolates; a real corner
// lies on one of its two surfaces. The sparse-point step catches the mixes far from both
// surfaces; this one the mixes near one of them, which would draw a wall a few cm off.
void remove_mixed_pixels(float mixed_pixel_m, MaskedScan& scan) {
  if (mixed_pixel_m <= 0.0f) return;
  std::array<float, kMaxBeams> nearest{};  // per beam its nearest usable echo, 0: none
  for (int b = 0; b < scan.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    for (int e = 0; e < scan.echo_count[beam]; ++e) {
      const MaskedEcho& echo = scan.echoes[beam][static_cast<std::size_t>(e)];
      if (echo.label != EchoLabel::kInvalid) {
        nearest[beam] = echo.range_m;
        break;
      }
    }
  }
  const float t = mixed_pixel_m;
  const auto at = [&](int i) { return nearest[static_cast<std::size_t>(i)]; };
  for (int b = 2; b + 2 < scan.beam_count; ++b) {
    const float r = at(b), l1 = at(b - 1), l2 = at(b - 2), r1 = at(b + 1), r2 = at(b + 2);
    if (r <= 0.0f || l1 <= 0.0f || l2 <= 0.0f || r1 <= 0.0f || r2 <= 0.0f) continue;
    const bool between = (l1 + t < r && r + t < r1) || (r1 + t < r && r + t < l1);
    if (!between) continue;
    if (std::abs(r - (2.0f * l1 - l2)) <= t || std::abs(r - (2.0f * r1 - r2)) <= t) continue;
    // Decided on `nearest`, taken before any change: independent of the order of the beams.
    auto& echoes = scan.echoes[static_cast<std::size_t>(b)];
    for (int e = 0; e < scan.echo_count[static_cast<std::size_t>(b)]; ++e) {
      if (echoes[static_cast<std::size_t>(e)].label != EchoLabel::kInvalid) {
        echoes[static_cast<std::size_t>(e)].label = EchoLabel::kInvalid;
        break;
      }
    }
  }
}

// Step 3 (Algorithm 9 line 4, eq. 6.2, 6.3): identifyReflection(). Returns n_surface.
int identify_reflection(float echo_difference_m, MaskedScan& scan) {
  int surface_count = 0;
  for (int b = 0; b < scan.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    const std::span echoes(scan.echoes[beam].data(), scan.echo_count[beam]);
    const auto usable = [](const MaskedEcho& echo) { return echo.label != EchoLabel::kInvalid; };
    const auto nearest = std::find_if(echoes.begin(), echoes.end(), usable);
    if (nearest == echoes.end()) continue;
    const auto farthest = std::find_if(echoes.rbegin(), echoes.rend(), usable);
    if (farthest->range_m - nearest->range_m <= echo_difference_m) continue;  // all valid
    for (auto& echo : echoes) {
      if (!usable(echo)) continue;
      const bool surface = echo.range_m - nearest->range_m <= echo_difference_m;
      echo.label = surface ? EchoLabel::kSurface : EchoLabel::kAffected;
      surface_count += surface ? 1 : 0;
    }
  }
  return surface_count;
}

std::span<const Eigen::Vector2f> gather_surface_points(const MaskedScan& scan,
                                                       std::span<Eigen::Vector2f> storage) {
  std::size_t count = 0;
  for (int b = 0; b < scan.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    for (int e = 0; e < scan.echo_count[beam] && count < storage.size(); ++e) {
      const MaskedEcho& echo = scan.echoes[beam][static_cast<std::size_t>(e)];
      if (echo.label != EchoLabel::kSurface) continue;
      storage[count++] = echo.range_m * beam_direction(scan, b);
    }
  }
  return storage.first(count);
}

// Step 5 (Algorithm 9 lines 7-22, eq. 6.4): in each object's sector (spanUpAngles() about the
// sensor, the origin) echoes in front of the line by more than eps_plane along the beam are
// valid, within it surface, behind it affected. Where sectors overlap, the nearest line along
// the beam decides. Outside every sector the labels of step 3 stay; invalid echoes stay invalid.
void remask_in_sectors(const PrefilterOptions& options, MaskedScan& scan) {
  std::array<Sector, kMaxLineObjects> sectors{};
  for (int o = 0; o < scan.object_count; ++o) {
    const LineSegment& object = scan.objects[static_cast<std::size_t>(o)];
    sectors[static_cast<std::size_t>(o)] =
        span_up_angles(object.first, object.last, options.sector_margin_rad);
  }
  for (int b = 0; b < scan.beam_count; ++b) {
    const float angle = scan.beam_angle(b);
    const Eigen::Vector2f direction = beam_direction(scan, b);
    float line_range_m = kNoLine;  // range along the beam at which it meets the nearest line
    for (int o = 0; o < scan.object_count; ++o) {
      if (!sectors[static_cast<std::size_t>(o)].contains(angle)) continue;
      const Line2& line = scan.objects[static_cast<std::size_t>(o)].line;
      const float cosine = line.normal.dot(direction);  // < 0: the beam runs towards the line
      if (cosine > -1e-6f) continue;
      line_range_m = std::min(line_range_m, line.offset / cosine);
    }
    if (line_range_m == kNoLine) continue;
    const auto beam = static_cast<std::size_t>(b);
    for (int e = 0; e < scan.echo_count[beam]; ++e) {
      MaskedEcho& echo = scan.echoes[beam][static_cast<std::size_t>(e)];
      if (echo.label == EchoLabel::kInvalid) continue;
      const float behind_m = echo.range_m - line_range_m;
      echo.label = behind_m < -options.plane_epsilon_m  ? EchoLabel::kValid
                   : behind_m > options.plane_epsilon_m ? EchoLabel::kAffected
                                                        : EchoLabel::kSurface;
    }
  }
}

// Step 6 (Algorithm 9 lines 23-27): G_out. Valid and surface points to mapping, affected ones
// held back.
void collect_points(MaskedScan& scan) {
  scan.point_count = 0;
  scan.held_back_count = 0;
  for (int b = 0; b < scan.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    const Eigen::Vector2f direction = beam_direction(scan, b);
    for (int e = 0; e < scan.echo_count[beam]; ++e) {
      const MaskedEcho& echo = scan.echoes[beam][static_cast<std::size_t>(e)];
      if (echo.label == EchoLabel::kInvalid) continue;
      const ScanPoint point{
          echo.range_m * direction.x(),  echo.range_m * direction.y(), echo.intensity,
          static_cast<std::uint16_t>(b), static_cast<std::uint8_t>(e), echo.label};
      if (echo.label == EchoLabel::kAffected) {
        scan.held_back[static_cast<std::size_t>(scan.held_back_count++)] = point;
      } else {
        scan.points[static_cast<std::size_t>(scan.point_count++)] = point;
      }
    }
  }
}

}  // namespace

void copy_scan_header(const LaserScan& scan, MaskedScan& out) {
  out.sequence = scan.sequence;
  out.host_time_ns = scan.host_time_ns;
  out.sensor_time_ms = scan.sensor_time_ms;
  out.beam_time_increment_s = scan.beam_time_increment_s;
  out.angle_min_rad = scan.angle_min_rad;
  out.angle_increment_rad = scan.angle_increment_rad;
  out.beam_count = std::clamp(scan.beam_count, 0, kMaxBeams);
  std::fill(out.echo_count.begin() + out.beam_count, out.echo_count.end(), 0);  // reused buffer
  out.object_count = 0;
  out.point_count = 0;
  out.held_back_count = 0;
}

Prefilter2D::Prefilter2D(const PrefilterOptions& options)
    : options_(options), extractor_(options.line_extraction()) {}

// Algorithm 9 (thesis section 6.1.2).
void Prefilter2D::filter(const LaserScan& scan, MaskedScan& out) {
  // Line 2, receiveScanTuple(): echoes nearest first, inside [d_min, d_max].
  receive_scan(scan, options_.range_min_m, options_.range_max_m, out);
  // Line 3, removeSparsePoints() (eq. 6.1).
  remove_sparse_points(options_, out);
  remove_mixed_pixels(options_.mixed_pixel_m, out);
  // Line 4, identifyReflection() (eq. 6.2, 6.3).
  const int surface_count = identify_reflection(options_.echo_difference_m, out);
  // Lines 5-6, findLine() on the surface points when there are enough of them.
  if (surface_count >= options_.min_surface_points) {
    SplitMix64 rng(scan_seed(options_.seed, scan.sequence));
    const LineSegments lines = extractor_.extract(gather_surface_points(out, surface_points_), rng);
    std::copy_n(lines.items.begin(), lines.count, out.objects.begin());
    out.object_count = lines.count;
    // Lines 7-22, spanUpAngles() and the re-mask inside each object's sector (eq. 6.4).
    remask_in_sectors(options_, out);
  }
  // Lines 23-27, G_out: valid and surface points to mapping, affected ones held back.
  collect_points(out);
}

void mask_unfiltered(const LaserScan& scan, float range_min_m, float range_max_m, MaskedScan& out) {
  copy_scan_header(scan, out);
  for (int b = 0; b < out.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    const EchoReturn& first = scan.echoes[beam][0];
    const bool kept =
        scan.echo_count[beam] > 0 && in_range(first.range_m, range_min_m, range_max_m);
    out.echo_count[beam] = kept ? 1 : 0;
    if (kept)
      out.echoes[beam][0] = MaskedEcho{first.range_m, first.intensity, EchoLabel::kValid, 0};
  }
  collect_points(out);
}

}  // namespace refmap::pipeline
