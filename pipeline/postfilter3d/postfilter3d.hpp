// The 3D Post-Filter (thesis section 6.2.3, Algorithms 18 and 19) and the 3D map update it drives
// (issue 7). Pure library, no threads, no I/O: the 3D stage owns one SweepHistory3d (storage
// chain: add() per sweep, after the 3D Pre-Filter) and calls PostFilter3d::run() on a trigger
// (as in 2D), then apply_map_update() on its OccupancyMap3d. No PCL or OctoMap in this header.
//
// Frame: the world frame of the sweeps (pipeline/sweep/sweep_assembler.hpp); metres, radians.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pipeline/masked_scan.hpp"                 // EchoLabel
#include "pipeline/prefilter3d/plane_geometry.hpp"  // PlaneRect, MergeRule
#include "pipeline/prefilter3d/prefilter3d.hpp"     // Object3d, Prefilter3dResult (no PCL)
#include "pipeline/prefilter3d/prefilter3d_options.hpp"
#include "pipeline/prefilter3d/votes3d.hpp"  // Votes3, ObjectKind
#include "pipeline/run_progress.hpp"
#include "pipeline/sweep/sweep_assembler.hpp"

namespace refmap::slam3d {
class OccupancyMap3d;
}

namespace refmap::pipeline::postfilter3d {

using prefilter3d::ObjectKind;
using prefilter3d::PlaneRect;
using prefilter3d::Votes3;

struct PostFilter3dOptions {
  // --- Classification (appendix A.6.2) ---------------------------------------------------------
  // A.6.2 lists the same parameters with the same values as the Pre-Filter's A.6.1 (outlier
  // filter, plane threshold and minimum points, vision cone, the three votes' thresholds), so
  // the Post-Filter reuses the Pre-Filter's option struct for them. Configuration keys:
  // postfilter3d.<field> with the prefilter3d field names (e.g. postfilter3d.icp_max_fitness).
  prefilter3d::PreFilter3dOptions classify{};

  // --- Storage chain (Algorithm 18): bounded history [refmap] ----------------------------------
  // Older sweeps are dropped first: 200 is 10 min at 10 rpm; a sweep with an object keeps ~1 MB
  // (its surface, behind and surrounding echoes), one without ~5 kB (postfilter3d_bench).
  int max_sweeps = 200;
  // Valid echoes of every sweep go into a world grid of this cell size (centroid per cell): the
  // target of the back-projection check and the "seen" test; it grows with the area, not time.
  float valid_cell_m = 0.05f;
  std::size_t max_valid_cells = 4'000'000;  // ~64 MB; further cells are not added (counted)
  // Surface and affected echoes kept per sweep (even subsample beyond: a sweep full of glass).
  int max_object_points_per_sweep = 60000;
  // Valid echoes are kept too where their beam crossed the plane of one of the sweep's
  // Pre-Filter objects within its rectangle grown by this margin and ended behind it or less
  // than extent_min_depth_m before it: a mirror echoes only near perpendicular incidence (the
  // Pre-Filter's rectangle is the echo window's part of it), while the phantoms behind it span
  // all of it and give the merged object its extent, and the surface around it bounds that
  // extent from outside (as in 2D: postfilter.keep_margin_m).
  float keep_margin_m = 0.5f;

  // --- Filter chain (Algorithm 19) [refmap] ----------------------------------------------------
  // The same plane across sweeps (world frame): normals within merge_angle_rad, each centre
  // within merge_offset_m of the other's plane, rectangles overlapping or at most merge_gap_m
  // apart. Defaults: the Pre-Filter's merge rule (5 deg, plane threshold, thres_mirrorcorner).
  float merge_angle_rad = 0.0872665f;
  float merge_offset_m = 0.05f;
  float merge_gap_m = 0.15f;
  // The merged plane is refitted on its members' surface echoes within this of the plane of all
  // of them (twice): one member whose sweep pose was off does not tilt it. 0: off.
  float refit_inlier_m = 0.02f;
  int max_objects = 32;
  // An echo behind an object is evidence of its extent (where its beam crossed the plane) only
  // when it lies deeper than this behind the plane: the wall or door a mirror leans on lies a
  // few cm behind it, seen directly past its edges (the 2D rule: 2 match distances). An echo
  // within this depth of the plane (either side) is a beam that did not go through: each edge
  // is placed halfway between the outermost beam through and the nearest such beam beyond it
  // (the lines of a sweep are 1.5 deg apart: 6 cm at 2.5 m).
  float extent_min_depth_m = 0.15f;

  // --- Map update [refmap] ---------------------------------------------------------------------
  // What is cleared behind a mirror lies at most this far behind its plane (the map's range).
  float clear_depth_m = 30.0f;
  // Mirrored echoes are folded back across the plane fitted to them (reflection_plane.hpp): the
  // one across which they land on what the sweeps saw directly, within reflect_max_angle_rad
  // and reflect_max_offset_m of the mirror's own plane (from its surface echoes, a patch of a few
  // cm: a 1 deg error there put room-mirror-3d's folded wall 5-9 cm off the real one). Pairs:
  // the nearest valid point within reflect_pair_m; fewer than reflect_min_pairs: the mirror's
  // own plane. false: always the mirror's own plane.
  bool reflect_fit = true;
  float reflect_pair_m = 0.15f;
  int reflect_min_pairs = 50;
  float reflect_max_angle_rad = 0.0524f;  // 3 deg
  float reflect_max_offset_m = 0.05f;
  // A mirrored echo that lands within this of its own line's optical centre is the robot seen
  // in the mirror (the Pre-Filter's box filter drops its direct echoes): not mapped.
  float self_radius_m = 0.3f;

  // The first problem as "postfilter3d.<field> = <value>: must be ...", or nullopt.
  std::optional<std::string> validate() const;
};

// One surface or affected echo as the history keeps it.
struct HistoryPoint3 {
  Eigen::Vector3f point{0.0f, 0.0f, 0.0f};   // world
  Eigen::Vector3f origin{0.0f, 0.0f, 0.0f};  // optical centre of its line, world
  float range_m = 0.0f;
  float intensity = 0.0f;  // raw
  // kSurface or kAffected as the Pre-Filter left it, or kValid: kept because its beam went
  // through (the grown rectangle of) one of the sweep's Pre-Filter objects (keep_margin_m).
  // kInvalid: dropped by the Pre-Filter's outlier filter but behind such an object (A.6.2 runs
  // the Post-Filter without the clean-up filters): evidence of the object's extent.
  EchoLabel label = EchoLabel::kSurface;
  std::int16_t object = -1;               // index into its HistorySweep3::objects, or -1
  std::uint16_t line = 0;                 // its scan line within the sweep
};

// What a later run needs of one sweep.
struct HistorySweep3 {
  std::int64_t index = 0;  // Sweep::index (the history is kept in this order)
  std::int64_t start_ns = 0, end_ns = 0;
  Eigen::Vector3f origin{0.0f, 0.0f, 0.0f};  // Sweep::origin
  std::vector<Eigen::Vector3f> line_origins;  // optical centre per line (Sweep::origin if not given)
  std::vector<prefilter3d::Object3d> objects;  // the Pre-Filter's, world frame
  std::vector<HistoryPoint3> points;           // surface, affected and kept valid echoes
  // Directions from `origin` the sweep had echoes in (2 deg cells, prefilter3d::ViewedDirections'
  // grid), one bit each: a mirrored point in a direction never seen cannot be checked.
  std::vector<std::uint8_t> viewed_bits;
  std::uint64_t valid_points = 0;
};

struct History3dMemory {
  std::size_t sweeps = 0, points = 0, valid_cells = 0, dropped_sweeps = 0, dropped_cells = 0;
  std::size_t sweep_bytes = 0, grid_bytes = 0;
  std::size_t total_bytes() const { return sweep_bytes + grid_bytes; }
};

// The storage chain (Algorithm 18). Kept sorted by Sweep::index: the same sweeps added in any
// order give the same history (and the same run). Not thread-safe.
class SweepHistory3d {
 public:
  explicit SweepHistory3d(const PostFilter3dOptions& options = {});
  ~SweepHistory3d();
  SweepHistory3d(SweepHistory3d&&) noexcept;
  SweepHistory3d& operator=(SweepHistory3d&&) noexcept;

  // Stores one pre-filtered sweep. `line_origins`: the optical centre of each line (size
  // sweep.lines; see line_origins() below); empty: Sweep::origin for every line (a standing
  // robot). False (nothing stored) for a sweep index already stored.
  bool add(const sweep::Sweep& sweep, const prefilter3d::Prefilter3dResult& result,
           std::span<const Eigen::Vector3d> line_origins = {});

  std::span<const HistorySweep3> sweeps() const;
  std::size_t size() const;
  // Centroids of the valid grid's cells, in cell order (independent of the add order).
  std::vector<Eigen::Vector3f> valid_centroids() const;
  // True when a valid echo of any sweep fell into the grid cell of p or one of its 26 neighbours.
  bool near_valid(const Eigen::Vector3f& p) const;
  History3dMemory memory() const;
  const PostFilter3dOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The optical centre of every line of a sweep: the robot pose at the line's middle beam time and
// the rig angle interpolated over the sweep (what the 3D stage knows when it adds a sweep).
// Lines without a pose get Sweep::origin.
std::vector<Eigen::Vector3d> line_origins(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
                                          const sweep::RigExtrinsics& rig);

// One object merged over the history's sweeps.
struct Classified3d {
  std::uint32_t id = 0;  // from 1, in the order of the run's result (by first sweep, then position)
  ObjectKind kind = ObjectKind::kUnknown;
  float confidence = 0.0f;  // postfilter::majority()'s
  PlaneRect rect;           // normal towards the viewpoints
  std::array<Eigen::Vector3f, 4> corners{};  // rect.corners()
  float width_m = 0.0f, height_m = 0.0f;
  Votes3 votes;  // over the accumulated evidence, each with its value
  int sweeps = 0;  // sweeps whose Pre-Filter objects merged into it
  std::vector<std::int64_t> sweep_indices;  // those sweeps' Sweep::index, ascending
  int surface_points = 0;  // history echoes on it (after the re-label against the merged object)
  int behind_points = 0;   // history echoes behind it
};

struct PostFilter3dStats {
  std::size_t sweeps = 0, pre_objects = 0, merged_objects = 0;
  std::size_t surface_points = 0, behind_points = 0, valid_cells = 0;
};

// The filter chain (Algorithm 19): merges the same plane across sweeps in the world frame,
// refits it on all its surface echoes (extent also from where the behind echoes' beams cross
// it), re-labels the history's echoes against it, and re-votes on the accumulated evidence.
class PostFilter3d {
 public:
  explicit PostFilter3d(const PostFilter3dOptions& options = {});  // must pass validate()
  ~PostFilter3d();
  PostFilter3d(const PostFilter3d&) = delete;
  PostFilter3d& operator=(const PostFilter3d&) = delete;

  // Deterministic in (options, history contents). `progress`, if given, follows its steps (a
  // watch may log them from another thread).
  std::vector<Classified3d> run(const SweepHistory3d& history, RunProgress* progress = nullptr);

  const PostFilter3dStats& last_run() const;
  const PostFilter3dOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct MapUpdate3dStats {
  std::size_t surface_voxels = 0;     // written by insert_surface (mirrors and panes)
  std::size_t cleared_voxels = 0;     // behind mirrors
  std::size_t reflected_points = 0;   // mirrored echoes inserted where they really are
  std::size_t glass_points = 0;       // held-back echoes behind panes inserted
  std::size_t viewpoints = 0;         // line origins that looked through a mirror
  std::size_t refitted_mirrors = 0;   // mirrors whose echoes were folded across a fitted plane
  std::size_t self_points = 0;        // mirrored echoes of the robot itself, not mapped
};

// The map edits after a run: a mirror's surface is inserted, what lies behind it as seen from
// the viewpoints that looked through it is cleared, its mirrored echoes are back-projected and
// inserted where they really are; a pane's surface is inserted and the echoes held back behind
// it are inserted, nothing is cleared. Unknown objects are left alone. Idempotent in effect:
// applying the same update twice leaves the same occupied voxels.
MapUpdate3dStats apply_map_update(const std::vector<Classified3d>& objects,
                                  const SweepHistory3d& history, slam3d::OccupancyMap3d& map,
                                  const PostFilter3dOptions& options,
                                  RunProgress* progress = nullptr);

}  // namespace refmap::pipeline::postfilter3d
