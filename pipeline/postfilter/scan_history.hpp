// The Post-Filter's storage chain (thesis Algorithm 10): every masked scan with the pose SLAM
// gave it, in the world frame. Memory is bounded (the thesis lists smart storage as future
// work): full data only for scans that saw surface or affected points (or looked at a known
// object), and of those only the points a re-label can change; every other scan is a compact
// summary. Valid points of all scans feed a world grid of centroids whose size grows with the
// explored area, not with time: the target of the back-projection check.
//
// Kept sorted by sequence, so scans added in any order give the same history. Not thread-safe.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include "pipeline/masked_scan.hpp"
#include "pipeline/postfilter/postfilter_options.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline::postfilter {

struct HistoryPoint {
  Eigen::Vector2f world{0.0f, 0.0f};  // m, world frame
  float intensity = 0.0f;             // raw
  std::uint16_t beam = 0;
  EchoLabel label = EchoLabel::kValid;  // as the Pre-Filter left it
  std::uint8_t echo : 7 = 0;            // rank in MaskedScan::echoes[beam]
  // Kept only because an object of an earlier run was known when the scan arrived. Such points
  // go to the map update but not into the votes or the fit, which would otherwise depend on
  // when earlier runs happened.
  std::uint8_t known_only : 1 = 0;
};

// What is kept of every scan.
struct ScanSummary {
  std::uint64_t sequence = 0;
  std::int64_t host_time_ns = 0;
  slam::Pose2 pose;  // world <- sensor
  std::uint16_t valid_count = 0, surface_count = 0, affected_count = 0;
  bool full = false;  // its points are in full_scans()
};

// A scan with points kept (surface, affected, and the valid points near objects).
struct FullScan {
  std::uint64_t sequence = 0;
  std::int64_t host_time_ns = 0;
  slam::Pose2 pose;                  // world <- sensor
  std::vector<HistoryPoint> points;  // beam order
  bool saw_reflection = false;       // had surface or affected points (else: a known object)
  std::uint8_t decimation = 0;       // halvings of its points by the memory budget
};

struct HistoryMemory {
  std::size_t scans = 0, full_scans = 0, points = 0, valid_cells = 0;
  std::size_t summary_bytes = 0, full_bytes = 0, grid_bytes = 0;
  std::size_t budget_bytes = 0;  // PostFilterOptions::history_max_mb (0: unbounded)
  // The budget's compaction so far: passes, halvings of a full scan's points, full scans
  // turned into summaries.
  std::uint64_t compactions = 0, decimated_scans = 0, summarised_scans = 0;
  std::size_t total_bytes() const { return summary_bytes + full_bytes + grid_bytes; }
};

// A cell of the valid-point grid with the distinct viewpoints that hit it: the sight lines
// (viewpoint -> centroid) that the map update tells apart into direct ones and ones through a
// mirror once the objects are known (slam/mirror_shadow.hpp).
struct ValidCellViews {
  static constexpr int kMaxViews = 8;
  Eigen::Vector2f centroid{0.0f, 0.0f};
  std::array<Eigen::Vector2f, kMaxViews> views{};
  int view_count = 0;
};

class ScanHistory {
 public:
  explicit ScanHistory(const PostFilterOptions& options = {}) : options_(options) {}

  // Stores one scan (sensor frame) with its pose. `known_objects` (world frame): objects found
  // by earlier runs; a scan whose points lie on or behind one is kept in full even without
  // surface or affected points, and points in their sectors are kept. Returns false (and
  // stores nothing) for a sequence already stored.
  bool add(const MaskedScan& scan, const slam::Pose2& world_from_sensor,
           std::span<const LineSegment> known_objects = {});

  std::span<const ScanSummary> summaries() const { return summaries_; }
  std::span<const FullScan> full_scans() const { return full_; }
  std::size_t size() const { return summaries_.size(); }

  // Centroids of the valid-point grid cells, in cell order (independent of the add order).
  std::vector<Eigen::Vector2f> valid_centroids() const;
  // The same cells with their viewpoints, in cell order. A cell keeps the first
  // ValidCellViews::kMaxViews scan positions (in the order added) at least valid_cell_m from
  // each other: poses closer than the grid's own resolution see a cell along the same beam
  // within its cell, one viewpoint (a robot standing still is one). Once full, a position from
  // a direction (one of kMaxViews equal sectors of bearing) none of the kept ones lies in
  // replaces one of the most crowded direction: a later beam from elsewhere may be one that
  // crossed a mirror.
  std::vector<ValidCellViews> valid_cell_views() const;
  // The valid-point grid's cell that holds `world`, or nullopt when no valid point fell in it.
  std::optional<ValidCellViews> valid_cell_at(const Eigen::Vector2f& world) const;

  HistoryMemory memory() const;

  // Over the memory budget (PostFilterOptions::history_max_mb): brings the history down to 90 %
  // of it (hysteresis: not one pass per scan). Oldest first: the full scans' points are halved
  // (every other point in beam order) level by level, down to an eighth, then the oldest full
  // scans keep only their summary. The summaries and the valid-point grid are never compacted
  // (the grid grows with the area, a summary is a pose and three counts). add() calls it.
  void compact();

  static constexpr int kMaxDecimation = 3;  // an eighth of the points at most: ~1 degree apart

 private:
  struct Cell {
    std::int64_t sum_x_um = 0, sum_y_um = 0;  // integer sums: the same in any order
    std::uint32_t count = 0;
    std::uint8_t view_count = 0;
    std::array<std::array<float, 2>, ValidCellViews::kMaxViews> views{};  // world, m
  };
  void add_valid(const Eigen::Vector2f& world, const Eigen::Vector2f& origin);
  static ValidCellViews views_of(const Cell& cell);

  PostFilterOptions options_;
  std::vector<ScanSummary> summaries_;  // sorted by sequence
  std::vector<FullScan> full_;          // sorted by sequence
  std::unordered_map<std::int64_t, Cell> cells_;
  std::size_t point_count_ = 0;
  std::uint64_t compactions_ = 0, decimated_ = 0, summarised_ = 0;
};

}  // namespace refmap::pipeline::postfilter
