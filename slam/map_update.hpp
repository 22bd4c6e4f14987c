// The map update from a classified object (thesis section 6.1.5, pushForceIn(); issue 6): the
// Post-Filter hands over a mirror or a pane of glass and, per scan that looked at it, the scan's
// pose and the points it measured behind it; this writes the result into the live TSD grid.
//
// Mirror: everything mapped behind it from those poses is a phantom. The cells seen through the
// mirror are reset to unknown: with MirrorShadow::kRays (slam/mirror_shadow.hpp) the cells the
// rays that went through it crossed, never a surface or free space seen directly; with kRegion
// (the default, slam/mirror_region_shadow.hpp) the union over the poses of the shadow the
// segment casts, down to the deepest behind point plus a margin. Each behind point is
// put back where it really is (its reflection across the line) and integrated along the reflected
// beam, from the mirror hit point on, so free space is carved only in front of the mirror where the
// light really went; finally the mirror's surface is forced in. Glass: the behind points are real
// (held back by the Pre-Filter only until the object was known); they are pushed from their own
// scan poses, free space through the pane included; finally the pane's surface is forced in.
//
// The surface goes in last so that the free space carved through or up to it cannot thin it,
// and force_surface (slam/tsd_edit.hpp) leaves one zero crossing on each side: a raycast from in
// front finds one surface where the truth has one.
//
// Not for the per-scan path: it allocates and visits the known cells behind the object.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "slam/mirror_shadow.hpp"
#include "slam/pose2.hpp"
#include "slam/reflection.hpp"
#include "slam/tsd_edit.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

enum class ObjectKind : std::uint8_t { kMirror, kGlass };

// A classified object: the segment a -> b in the world frame (m).
struct ReflectiveObject {
  Eigen::Vector2f a{0.0f, 0.0f};
  Eigen::Vector2f b{0.0f, 0.0f};
  ObjectKind kind = ObjectKind::kMirror;
};

// One scan that looked at the object: its pose and what it measured behind the object.
struct ObjectObservation {
  Pose2 world_from_sensor;
  // Sensor frame (m), in beam order: the points of this scan whose beams passed through the
  // object (pipeline::ScanPoint x_m, y_m of the re-labelled "behind" points). May be empty: the
  // pose still bounds the region erased behind a mirror.
  std::vector<Eigen::Vector2f> behind;
  float beam_increment = 0.0f;  // rad: the scan's angular step (TsdGrid::push; 0: no gap fill)
};

// How a mirror's update finds what it erases (config map_update.mirror_shadow).
enum class MirrorShadow : std::uint8_t {
  // The rays that went through the mirror (slam/mirror_shadow.hpp): the observations' behind
  // points and the history's sight lines given as MirrorEvidence; a surface seen directly from
  // two viewpoints and free space seen directly are kept (issue 15, "Do no harm").
  kRays,
  // Before issue 15: the region the segment's end points cast from every viewpoint, down to a
  // depth, with the heuristics below (erase_margin_m .. keep_real_behind_mirror).
  kRegion,
};

struct MapUpdateOptions {
  // kRays: the region erase takes surfaces and free space it has no evidence against (real walls
  // seen directly, docs/eval.md "The rays shadow the default"; issue 15, "Do no harm").
  MirrorShadow mirror_shadow = MirrorShadow::kRays;
  // A beam counts as passing through the object this far beyond the fitted end points (m,
  // >= 0): the fitted ends come from the extreme inliers, the real edge may be a little beyond.
  float segment_margin_m = 0.02f;
  // Mirror: erase behind the line down to the deepest behind point plus this (m, >= 0), the
  // truncation band of the deepest phantom surface included.
  float erase_margin_m = 0.5f;
  // Mirror: never erase deeper than this behind the line (m, > 0); also the depth used when no
  // observation brings a behind point. Appendix A: TSD-SLAM max_range 30 m.
  float max_erase_depth_m = 30.0f;
  // Mirror: beyond that depth, down to max_erase_depth_m, also erase the cells in the shadows
  // that lie near a surface (|tsd| < 1) whose mirror image across the line lies near a mapped
  // surface too: the phantoms of scans the Post-Filter kept only as summaries (no echo from the
  // mirror, so their points are not among the behind points and do not set the depth). A real
  // room behind a mirror wall keeps its walls unless they mirror onto walls in front.
  bool erase_far_mirrored_surfaces = true;
  // Mirror: within the erase depth, keep a mapped surface (and its band) that no phantom
  // explains: not within 10 cm of a behind point, and its mirror image across the line no
  // mapped surface. A wall behind a free-standing mirror is real and was seen from elsewhere;
  // without this, a replay (updates at its end) would lose it for good.
  bool keep_real_behind_mirror = true;
  // The robot's own footprint around the scanner (m, [0, 5]; config robot.footprint_radius_m):
  // a mirror faced squarely shows the robot, so a surface whose mirror image lies this close to
  // where the robot stood is its own reflection and erased. Default: a Pioneer 3-DX (455 x 381
  // mm body, the scanner at its centre: circumscribed radius 0.30 m), a common indoor platform
  // for the UTM-30LX.
  float robot_footprint_radius_m = 0.30f;
  ForceSurfaceOptions surface;

  // Empty when valid, else the reason.
  std::string validate() const;
};

struct MapUpdateReport {
  int observations_used = 0;         // observations whose pose is off the object's line
  int points_integrated = 0;         // behind points written (mirror: at their true positions)
  int points_rejected = 0;           // behind points whose beam did not pass through the object
  int points_rebounced = 0;          // mirror: of points_integrated, reflected again by another
  int points_mirrored_beyond = 0;    // glass: beams that met a mirror past the pane (not written)
  int points_hidden = 0;  // mirror: true points behind a surface already mapped (not written)
  std::size_t cells_erased = 0;      // mirror: known cells reset behind it
  float erase_depth_m = 0.0f;        // mirror, region: depth of the erased region behind the line
  std::size_t far_cells_erased = 0;  // mirror, region: of cells_erased, mirrored surfaces beyond it
  ShadowEraseCount shadow;           // mirror, rays: what the shadow held and what was kept
  ForcedSurface surface;             // the object's surface as forced in (step 4)
  std::string error;                 // non-empty: the grid was left unchanged
};

// The history's evidence for a mirror's rays shadow (MirrorShadow::kRays), world frame.
struct MirrorEvidence {
  // Sight lines of measured beams that may have crossed the mirror (those that did not are
  // ignored), in addition to the observations' behind points.
  std::span<const SightLine> through;
  const DirectEvidence* direct = nullptr;  // null: nothing is protected
  // The run's mirrors other than this object. A beam reflected by this mirror that meets one of
  // them is reflected again there before it reaches its true point (facing mirrors,
  // slam/reflection.hpp follow_reflections); a beam through this pane that meets one shows that
  // mirror's phantom and is not written.
  std::span<const MirrorSegment> mirrors;
};

// Applies the update for one object. The object's front (the face forced in) is the side most
// observations were taken from; each observation's "behind" is the side opposite its own pose.
MapUpdateReport apply_object_update(TsdGrid& grid, const ReflectiveObject& object,
                                    std::span<const ObjectObservation> observations,
                                    const MapUpdateOptions& options = {},
                                    const MirrorEvidence& evidence = {});

}  // namespace refmap::slam
