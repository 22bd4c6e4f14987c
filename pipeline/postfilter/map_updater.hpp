// The map update of each newly decided object (or one whose kind or ends changed), built on the
// Post-Filter's thread from the history points behind it (issue 6) and handed to the SLAM stage.
//
// Live (the pipeline running, issue 15): the updates of one Post-Filter run are computed on a
// copy of the SLAM map (Pipeline2d::copy_map()), diffed against it and submitted as one
// ApplyDelta, which the SLAM thread writes a slice of cells per scan; it never holds the SLAM
// thread for the update's computation. Before that, each mirror is submitted as a KnownMirror,
// so SLAM stops mapping its reflections while the update is computed. The cells SLAM wrote
// since the copy (conflicts) keep SLAM's value (counted); a delta with such a cell among those
// it resets, or whose epoch ended (a reset, a relocalisation, a lost track; dropped whole),
// comes back in an UpdateOutcome: its objects are recomputed at the next run.
// After the pipeline finished (a replay's run at the end): whole ApplyObject edits, applied by
// Pipeline2d::apply_pending_edits() on the calling thread, as before.
//
// Order matters because a mirror's erase reaches into the shadow it casts from every pose in
// front of it: glass goes first (the rooms behind it are real, and the mirror's far erase judges
// a phantom by its image on the real map), then mirrors, and after any mirror every pane once
// more, since a mirror's shadow may cover what lies behind a pane (drive-by: the backgrounds of
// the glass samples lie in the shadows of the mirror samples further along the aisle).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "pipeline/pipeline2d.hpp"
#include "pipeline/postfilter/postfilter2d.hpp"
#include "pipeline/postfilter/postfilter_stage.hpp"
#include "pipeline/postfilter/shadow_evidence.hpp"

namespace refmap::pipeline::postfilter {

// The history's evidence of one Post-Filter run (shadow_evidence.hpp): its valid-point cells
// with their viewpoints, and what they saw directly, past every object of the run.
struct RunEvidence {
  ShadowEvidenceOptions options;
  std::vector<ValidCellViews> cells;
  std::shared_ptr<const slam::DirectEvidence> direct;
};
RunEvidence run_evidence(const PostFilter2d& filter, std::span<const ReflectiveObject> objects,
                         const slam::MapUpdateOptions& options);

// The map update of one decided object: one observation per scan that saw something behind it
// (sensor frame), and for a mirror every few poses of `trajectory` in front of it; with
// `evidence` (a mirror, MirrorShadow::kRays) the history's sight lines through it and the
// run's direct evidence.
std::shared_ptr<MapEdit::ObjectUpdate> object_update(const ReflectiveObject& o,
                                                     const PostFilter2d& filter,
                                                     const TrajectoryLog& trajectory,
                                                     const slam::MapUpdateOptions& options,
                                                     const RunEvidence* evidence = nullptr);

struct MapUpdaterStats {
  std::uint64_t submitted = 0;   // object updates handed to the SLAM stage
  std::uint64_t recomputed = 0;  // of those, recomputed after a conflicted or dropped delta
  std::uint64_t deltas = 0;      // live: ApplyDelta edits submitted
  double last_compute_ms = 0.0;  // live: copy, update and diff of the last delta
};

class MapUpdater {
 public:
  // `pipe` may still be null when the first run comes (the Post-Filter exists first).
  MapUpdater(Pipeline2d*& pipe, const slam::MapUpdateOptions& options)
      : pipe_(pipe), options_(options) {}

  // The Post-Filter's thread, after each run.
  void operator()(const ObjectsSnapshot& snap, const PostFilter2d& filter);
  MapUpdaterStats stats() const;

 private:
  struct Applied {
    ObjectKind kind;
    Eigen::Vector2f a, b;
  };
  struct Pending {  // one object's update of this run
    std::uint32_t id;
    Applied as;
    std::shared_ptr<const MapEdit::ObjectUpdate> update;
  };
  void take_outcomes();
  bool changed(const ReflectiveObject& o) const;
  void submit_whole(const std::vector<Pending>& pending);
  void submit_live(const std::vector<Pending>& pending);

  Pipeline2d*& pipe_;
  slam::MapUpdateOptions options_;
  std::map<std::uint32_t, Applied> applied_;
  // Live deltas submitted and not yet reported back: their objects, and the delta itself (held
  // so that the SLAM thread never frees it).
  struct InFlight {
    std::vector<std::uint32_t> objects;
    std::shared_ptr<const MapEdit::DeltaUpdate> delta;
  };
  std::map<std::uint64_t, InFlight> in_flight_;
  std::uint64_t next_delta_id_ = 1;
  std::atomic<std::uint64_t> submitted_{0}, recomputed_{0}, deltas_{0};
  std::atomic<double> last_compute_ms_{0.0};
};

}  // namespace refmap::pipeline::postfilter
