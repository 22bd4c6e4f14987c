// The 2D Post-Filter (thesis section 6.1.3, Algorithms 10-13) as a pure library: add() is the
// storage chain, run() the filter chain (object fit over the history, re-label of every stored
// point against every object as seen from the pose of its scan, the three votes, the majority).
// No threads, no I/O: the owner calls add() per scan and run() per trigger (Loop-Closure,
// POST /api/v1/postfilter, end of a replay), from one thread.
//
// Incremental: run() may be called again on a longer history. An object found again keeps its
// id; an earlier decision is not undone by a later run with less support for that object
// (fewer supporting scans), and a decided object the later fit misses is kept.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "pipeline/line_fit.hpp"
#include "pipeline/masked_scan.hpp"
#include "pipeline/postfilter/history_geometry.hpp"
#include "pipeline/postfilter/postfilter_options.hpp"
#include "pipeline/postfilter/scan_history.hpp"
#include "pipeline/postfilter/votes.hpp"
#include "pipeline/run_progress.hpp"
#include "slam/pose2.hpp"

namespace refmap::pipeline::postfilter {

struct SeenAt {
  std::uint64_t sequence = 0;
  std::int64_t host_time_ns = 0;
};

struct ReflectiveObject {
  std::uint32_t id = 0;  // stable across runs, from 1
  ObjectKind kind = ObjectKind::kUnknown;
  Eigen::Vector2f a{0.0f, 0.0f}, b{0.0f, 0.0f};  // world frame end points (m)
  float length_m = 0.0f;
  Line2 line;  // world frame
  Votes votes;
  float confidence = 0.0f;   // see Decision
  int supporting_scans = 0;  // scans whose surface points the fit took
  int surface_points = 0;    // history points on it after the re-label (those the votes used)
  int behind_points = 0;     // history points behind it after the re-label (all: behind_points())
  SeenAt first_seen, last_seen;  // of the supporting scans
  int decided_in_run = 0;        // the run (1, 2, ...) whose votes the kind comes from
};

// The object a re-run reports for one found again: `earlier` as it was (only the point counts
// refreshed) when it was decided (mirror or glass) and either better supported (more supporting
// scans) than `fresh` or not refitted at all (`refitted` false: this run's fit missed it);
// otherwise `fresh` with the earlier id and the earlier first sighting.
ReflectiveObject reconcile(const ReflectiveObject& earlier, const ReflectiveObject& fresh,
                           bool refitted);

struct PostFilterRunStats {
  int run = 0;
  std::size_t history_scans = 0, full_scans = 0;
  std::size_t surface_samples = 0;  // Pre-Filter surface points the fit saw
  std::size_t relabelled_valid = 0, relabelled_surface = 0, relabelled_behind = 0;
  std::size_t valid_cells = 0;    // target points of the back-projection check
  std::size_t mirror_images = 0;  // fitted lines that were a mirror's image in another mirror
};

class PostFilter2d {
 public:
  // `options` must pass validate().
  explicit PostFilter2d(const PostFilterOptions& options = {});

  // Storage chain (Algorithm 10). False for a sequence already stored.
  bool add(const MaskedScan& scan, const slam::Pose2& world_from_sensor);

  // Filter chain (Algorithm 11) over the whole history; returns objects() (ordered by id).
  // `progress`, if given, follows its steps (a watch may log them from another thread).
  const std::vector<ReflectiveObject>& run(RunProgress* progress = nullptr);

  const std::vector<ReflectiveObject>& objects() const { return objects_; }
  // History points behind object `id` after the last run (empty for an unknown id).
  std::span<const BehindPoint> behind_points(std::uint32_t id) const;

  const ScanHistory& history() const { return history_; }
  const PostFilterRunStats& last_run() const { return stats_; }
  const PostFilterOptions& options() const { return options_; }

 private:
  PostFilterOptions options_;
  ScanHistory history_;
  std::vector<ReflectiveObject> objects_;
  std::vector<LineSegment> known_;  // objects_ as segments, for the storage chain
  std::map<std::uint32_t, std::vector<BehindPoint>> behind_;
  std::uint32_t next_id_ = 1;
  int last_run_number_ = 0;
  PostFilterRunStats stats_;
};

}  // namespace refmap::pipeline::postfilter
