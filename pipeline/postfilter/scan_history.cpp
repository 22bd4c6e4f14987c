#include "pipeline/postfilter/scan_history.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "pipeline/postfilter/history_geometry.hpp"
#include "pipeline/sector.hpp"

namespace refmap::pipeline::postfilter {

namespace {

constexpr int kMaxKeepSectors = kMaxLineObjects + 64;

std::int64_t cell_key(const Eigen::Vector2f& p, float cell_m) {
  const auto ix = static_cast<std::int64_t>(std::floor(p.x() / cell_m));
  const auto iy = static_cast<std::int64_t>(std::floor(p.y() / cell_m));
  return (ix << 32) ^ (iy & 0xFFFFFFFFLL);
}

// One of ValidCellViews::kMaxViews equal sectors of bearing from a cell's point to a viewpoint.
int view_sector(const Eigen::Vector2f& point, const Eigen::Vector2f& viewpoint) {
  constexpr float kTwoPi = 6.28318530718f;
  const Eigen::Vector2f d = viewpoint - point;
  const float unit = (std::atan2(d.y(), d.x()) + 0.5f * kTwoPi) / kTwoPi;  // [0, 1]
  return std::min(static_cast<int>(unit * ValidCellViews::kMaxViews),
                  ValidCellViews::kMaxViews - 1);
}

}  // namespace

void ScanHistory::add_valid(const Eigen::Vector2f& world, const Eigen::Vector2f& origin) {
  Cell& cell = cells_[cell_key(world, options_.valid_cell_m)];
  cell.sum_x_um += std::llround(static_cast<double>(world.x()) * 1e6);
  cell.sum_y_um += std::llround(static_cast<double>(world.y()) * 1e6);
  ++cell.count;
  const float baseline = options_.valid_cell_m;
  for (int k = 0; k < cell.view_count; ++k) {
    const auto& v = cell.views[static_cast<std::size_t>(k)];
    const float dx = v[0] - origin.x(), dy = v[1] - origin.y();
    if (dx * dx + dy * dy < baseline * baseline) return;  // the same viewpoint
  }
  if (cell.view_count < ValidCellViews::kMaxViews) {
    cell.views[cell.view_count++] = {origin.x(), origin.y()};
    return;
  }
  // Full: a view from a direction none of the kept ones came from replaces the latest view of
  // the most crowded direction. The first views of a cell often all came from one side (a wall
  // seen along a corridor); a later beam from elsewhere may be the one that crossed a mirror,
  // whose shadow is drawn from these sight lines (corridor-glass: the cabinet behind its mirror).
  std::array<int, ValidCellViews::kMaxViews> in_sector{};
  std::array<int, ValidCellViews::kMaxViews> latest{};
  for (int k = 0; k < cell.view_count; ++k) {
    const auto& v = cell.views[static_cast<std::size_t>(k)];
    const int sector = view_sector(world, {v[0], v[1]});
    ++in_sector[static_cast<std::size_t>(sector)];
    latest[static_cast<std::size_t>(sector)] = k;
  }
  if (in_sector[static_cast<std::size_t>(view_sector(world, origin))] > 0) return;
  const auto crowded = std::max_element(in_sector.begin(), in_sector.end());
  const int slot = latest[static_cast<std::size_t>(crowded - in_sector.begin())];
  cell.views[static_cast<std::size_t>(slot)] = {origin.x(), origin.y()};
}

bool ScanHistory::add(const MaskedScan& scan, const slam::Pose2& world_from_sensor,
                      std::span<const LineSegment> known_objects) {
  const auto summary_at = std::lower_bound(
      summaries_.begin(), summaries_.end(), scan.sequence,
      [](const ScanSummary& s, std::uint64_t sequence) { return s.sequence < sequence; });
  if (summary_at != summaries_.end() && summary_at->sequence == scan.sequence) return false;

  ScanSummary summary;
  summary.sequence = scan.sequence;
  summary.host_time_ns = scan.host_time_ns;
  summary.pose = world_from_sensor;
  const Eigen::Vector2f origin = world_from_sensor * Eigen::Vector2f::Zero();
  for (const ScanPoint& p : scan.mapping_points()) {
    if (p.label == EchoLabel::kSurface) {
      ++summary.surface_count;
    } else {
      ++summary.valid_count;
      add_valid(world_from_sensor * Eigen::Vector2f(p.x_m, p.y_m), origin);
    }
  }
  summary.affected_count = static_cast<std::uint16_t>(scan.held_back_count);

  // Sectors in which valid points may turn out to be on or behind an object (sensor frame).
  std::array<ObjectView, kMaxKeepSectors> keep{};
  int keep_count = 0;
  for (const LineSegment& object : scan.object_view()) {
    if (keep_count == kMaxKeepSectors) break;
    keep[static_cast<std::size_t>(keep_count++)] = view_from(
        stretched(object, options_.keep_margin_m), slam::Pose2{}, options_.sector_margin_rad);
  }
  const int own_count = keep_count;
  bool sees_known = false;
  for (const LineSegment& object :
       options_.keep_known_object_scans ? known_objects : std::span<const LineSegment>{}) {
    if (keep_count == kMaxKeepSectors) break;
    const ObjectView view = view_from(stretched(object, options_.keep_margin_m), world_from_sensor,
                                      options_.sector_margin_rad);
    keep[static_cast<std::size_t>(keep_count++)] = view;
    const ObjectView exact = view_from(object, world_from_sensor, options_.sector_margin_rad);
    for (const ScanPoint& p : scan.mapping_points()) {
      const Placement where = place(exact, {p.x_m, p.y_m}, options_.plane_epsilon_m).placement;
      if (where == Placement::kOn || where == Placement::kBehind) {
        sees_known = true;
        break;
      }
    }
  }

  summary.full = summary.surface_count > 0 || summary.affected_count > 0 || sees_known;
  summaries_.insert(summary_at, summary);
  if (!summary.full) return true;

  FullScan full;
  full.sequence = scan.sequence;
  full.host_time_ns = scan.host_time_ns;
  full.pose = world_from_sensor;
  full.saw_reflection = summary.surface_count > 0 || summary.affected_count > 0;
  // 0: not kept; 1: near one of the scan's own objects; 2: only near a known object.
  const auto keep_valid = [&](const ScanPoint& p) {
    const float angle = std::atan2(p.y_m, p.x_m);
    int reason = 0;
    for (int k = 0; k < keep_count && reason != 1; ++k) {
      if (keep[static_cast<std::size_t>(k)].sector.contains(angle)) reason = k < own_count ? 1 : 2;
    }
    return reason;
  };
  // Mapping points and held-back points, merged back into beam order.
  const auto to_history = [&](const ScanPoint& p, bool known_only) {
    HistoryPoint h;
    h.world = world_from_sensor * Eigen::Vector2f(p.x_m, p.y_m);
    h.intensity = p.intensity;
    h.beam = p.beam;
    h.label = p.label;
    h.echo = p.echo & 0x7F;
    h.known_only = known_only || !full.saw_reflection ? 1 : 0;
    return h;
  };
  for (const ScanPoint& p : scan.mapping_points()) {
    if (p.label == EchoLabel::kSurface) {
      full.points.push_back(to_history(p, false));
    } else if (const int reason = keep_valid(p); reason != 0) {
      full.points.push_back(to_history(p, reason == 2));
    }
  }
  for (const ScanPoint& p : scan.affected_points()) full.points.push_back(to_history(p, false));
  std::sort(full.points.begin(), full.points.end(),
            [](const HistoryPoint& a, const HistoryPoint& b) {
              return a.beam != b.beam ? a.beam < b.beam : a.echo < b.echo;
            });
  full.points.shrink_to_fit();
  point_count_ += full.points.size();
  const auto full_at = std::lower_bound(
      full_.begin(), full_.end(), scan.sequence,
      [](const FullScan& s, std::uint64_t sequence) { return s.sequence < sequence; });
  full_.insert(full_at, std::move(full));
  compact();
  return true;
}

void ScanHistory::compact() {
  if (!(options_.history_max_mb > 0.0)) return;
  const auto budget = static_cast<std::size_t>(options_.history_max_mb * 1024.0 * 1024.0);
  if (memory().total_bytes() <= budget) return;
  const std::size_t target = budget / 10 * 9;
  const auto over = [&] { return memory().total_bytes() > target; };
  ++compactions_;
  for (int level = 0; level < kMaxDecimation && over(); ++level) {
    for (FullScan& f : full_) {  // sorted by sequence: oldest first
      if (!over()) break;
      if (f.decimation != level) continue;
      std::size_t kept = 0;
      for (std::size_t k = 0; k < f.points.size(); k += 2) f.points[kept++] = f.points[k];
      point_count_ -= f.points.size() - kept;
      f.points.resize(kept);
      f.points.shrink_to_fit();
      ++f.decimation;
      ++decimated_;
    }
  }
  std::size_t summarised = 0;
  while (summarised < full_.size() && over()) {
    const FullScan& f = full_[summarised];
    point_count_ -= f.points.size();
    const auto s =
        std::lower_bound(summaries_.begin(), summaries_.end(), f.sequence,
                         [](const ScanSummary& x, std::uint64_t q) { return x.sequence < q; });
    if (s != summaries_.end() && s->sequence == f.sequence) s->full = false;
    ++summarised;
  }
  if (summarised > 0) {
    full_.erase(full_.begin(), full_.begin() + static_cast<std::ptrdiff_t>(summarised));
    summarised_ += summarised;
  }
}

std::vector<Eigen::Vector2f> ScanHistory::valid_centroids() const {
  std::vector<std::pair<std::int64_t, Eigen::Vector2f>> keyed;
  keyed.reserve(cells_.size());
  for (const auto& [key, cell] : cells_) {
    const double n = static_cast<double>(cell.count);
    keyed.emplace_back(key, Eigen::Vector2f(static_cast<float>(cell.sum_x_um / n * 1e-6),
                                            static_cast<float>(cell.sum_y_um / n * 1e-6)));
  }
  std::sort(keyed.begin(), keyed.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Eigen::Vector2f> out;
  out.reserve(keyed.size());
  for (const auto& entry : keyed) out.push_back(entry.second);
  return out;
}

ValidCellViews ScanHistory::views_of(const Cell& c) {
  ValidCellViews out;
  const double n = static_cast<double>(c.count);
  out.centroid = Eigen::Vector2f(static_cast<float>(c.sum_x_um / n * 1e-6),
                                 static_cast<float>(c.sum_y_um / n * 1e-6));
  out.view_count = c.view_count;
  for (int k = 0; k < c.view_count; ++k) {
    const auto& v = c.views[static_cast<std::size_t>(k)];
    out.views[static_cast<std::size_t>(k)] = Eigen::Vector2f(v[0], v[1]);
  }
  return out;
}

std::vector<ValidCellViews> ScanHistory::valid_cell_views() const {
  std::vector<std::pair<std::int64_t, const Cell*>> keyed;
  keyed.reserve(cells_.size());
  for (const auto& [key, cell] : cells_) keyed.emplace_back(key, &cell);
  std::sort(keyed.begin(), keyed.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<ValidCellViews> out;
  out.reserve(keyed.size());
  for (const auto& entry : keyed) out.push_back(views_of(*entry.second));
  return out;
}

std::optional<ValidCellViews> ScanHistory::valid_cell_at(const Eigen::Vector2f& world) const {
  const auto it = cells_.find(cell_key(world, options_.valid_cell_m));
  if (it == cells_.end()) return std::nullopt;
  return views_of(it->second);
}

HistoryMemory ScanHistory::memory() const {
  HistoryMemory m;
  m.scans = summaries_.size();
  m.full_scans = full_.size();
  m.points = point_count_;
  m.valid_cells = cells_.size();
  m.summary_bytes = summaries_.capacity() * sizeof(ScanSummary);
  m.full_bytes = full_.capacity() * sizeof(FullScan) + point_count_ * sizeof(HistoryPoint);
  // An unordered_map node holds key, value and a next pointer; plus one bucket pointer each.
  m.grid_bytes = cells_.size() * (sizeof(std::int64_t) + sizeof(Cell) + 2 * sizeof(void*));
  m.budget_bytes = options_.history_max_mb > 0.0
                       ? static_cast<std::size_t>(options_.history_max_mb * 1024.0 * 1024.0)
                       : 0;
  m.compactions = compactions_;
  m.decimated_scans = decimated_;
  m.summarised_scans = summarised_;
  return m;
}

}  // namespace refmap::pipeline::postfilter
