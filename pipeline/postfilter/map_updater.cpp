#include "pipeline/postfilter/map_updater.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "pipeline/postfilter/shadow_evidence.hpp"

namespace refmap::pipeline::postfilter {
namespace {

constexpr std::size_t kViewpointStride = 5;
constexpr float kViewpointRange = 30.0f;          // m
constexpr float kBeamIncrement = 0.00436332313f;  // UTM-30LX-EW: 360 / 1440 degrees

// Every pose of the trajectory in front of the mirror bounds the region erased behind it, not
// only the scans the history kept in full: a scan from before the mirror was known may have
// mapped its reflection as a wall with no echo to flag it. One pose in every few.
void add_viewpoints(MapEdit::ObjectUpdate& update, const ReflectiveObject& o,
                    const TrajectoryLog& log) {
  const std::size_t n = log.size();
  float side = 0.0f;  // where the observing scans stood
  for (const auto& obs : update.observations) {
    side += o.line.signed_distance(Eigen::Vector2f(static_cast<float>(obs.world_from_sensor.x),
                                                   static_cast<float>(obs.world_from_sensor.y)));
  }
  for (std::size_t i = 0; i < n; i += kViewpointStride) {
    const slam::Pose2& pose = log.at(i).pose;
    const float d = o.line.signed_distance(
        Eigen::Vector2f(static_cast<float>(pose.x), static_cast<float>(pose.y)));
    if (d * side <= 0.0f || std::abs(d) > kViewpointRange) continue;
    update.observations.push_back({pose, {}, kBeamIncrement});
  }
}

}  // namespace

std::shared_ptr<MapEdit::ObjectUpdate> object_update(const ReflectiveObject& o,
                                                     const PostFilter2d& filter,
                                                     const TrajectoryLog& trajectory,
                                                     const slam::MapUpdateOptions& options,
                                                     const RunEvidence* evidence) {
  auto update = std::make_shared<MapEdit::ObjectUpdate>();
  update->object = {
      o.a, o.b,
      o.kind == ObjectKind::kMirror ? slam::ObjectKind::kMirror : slam::ObjectKind::kGlass};
  update->options = options;
  // One observation per scan that saw something behind the object, in its sensor frame.
  std::map<std::uint64_t, std::size_t> by_scan;
  for (const BehindPoint& p : filter.behind_points(o.id)) {
    auto [slot, fresh] = by_scan.try_emplace(p.sequence, update->observations.size());
    if (fresh) update->observations.push_back({p.scan_pose, {}, kBeamIncrement});
    update->observations[slot->second].behind.push_back(p.scan_pose.inverse() * p.world);
  }
  if (o.kind == ObjectKind::kMirror) add_viewpoints(*update, o, trajectory);
  if (o.kind == ObjectKind::kMirror && evidence != nullptr &&
      options.mirror_shadow == slam::MirrorShadow::kRays) {
    update->through = through_sight_lines(evidence->cells, o, evidence->options);
    update->direct = evidence->direct;
  }
  return update;
}

RunEvidence run_evidence(const PostFilter2d& filter, std::span<const ReflectiveObject> objects,
                         const slam::MapUpdateOptions& options) {
  RunEvidence e;
  e.options.segment_margin_m = options.segment_margin_m;
  e.options.plane_epsilon_m = filter.options().plane_epsilon_m;
  e.options.cell_m = filter.options().valid_cell_m;
  e.options.beam_increment = kBeamIncrement;
  e.cells = filter.history().valid_cell_views();
  e.direct = direct_evidence(e.cells, objects, e.options);
  return e;
}

void MapUpdater::operator()(const ObjectsSnapshot& snap, const PostFilter2d& filter) {
  if (!pipe_) return;
  take_outcomes();
  std::vector<const ReflectiveObject*> glass, mirrors;
  for (const ReflectiveObject& o : snap.objects) {
    if (o.kind == ObjectKind::kUnknown) continue;
    (o.kind == ObjectKind::kMirror ? mirrors : glass).push_back(&o);
  }
  // At the end (the SLAM stage finished), after live updates: every mirror again, whole, on the
  // final map. A live delta left the cells SLAM wrote meanwhile alone, and scans after it added
  // to the shadow; the lossless run applies its updates only here, once, on the same history.
  // Mirrors only: a redone mirror brings every pane after it (below), and a pane alone is kept by
  // its surface forced again (pipeline/known_objects.hpp) without rewriting its whole band
  // behind it once more (what beams through it measured there).
  const bool redo_mirrors = pipe_->finished() && deltas_.load(std::memory_order_relaxed) > 0;
  std::vector<Pending> pending;
  // The history's evidence, once per run that updates a mirror (shadow_evidence.hpp).
  std::optional<RunEvidence> evidence;
  const auto add = [&](const ReflectiveObject& o) {
    if (o.kind == ObjectKind::kMirror && !evidence && options_.mirror_shadow == slam::MirrorShadow::kRays) {
      evidence = run_evidence(filter, snap.objects, options_);
    }
    auto update = object_update(o, filter, pipe_->trajectory_log(), options_,
                                evidence ? &*evidence : nullptr);
    for (const ReflectiveObject* m : mirrors)
      if (m->id != o.id) update->other_mirrors.push_back({m->a, m->b});
    pending.push_back({o.id, {o.kind, o.a, o.b}, std::move(update)});
  };
  for (const ReflectiveObject* o : glass) {
    if (changed(*o)) add(*o);
  }
  bool mirror_changed = false;
  for (const ReflectiveObject* o : mirrors) {
    if (redo_mirrors || changed(*o)) {
      add(*o);
      mirror_changed = true;
    }
  }
  if (mirror_changed) {
    for (const ReflectiveObject* o : glass) add(*o);
  }
  if (pending.empty()) return;
  if (pipe_->finished()) {
    submit_whole(pending);
  } else {
    submit_live(pending);
  }
}

void MapUpdater::take_outcomes() {
  while (const auto outcome = pipe_->take_outcome()) {
    const auto it = in_flight_.find(outcome->id);
    if (it == in_flight_.end()) continue;
    // Computed against a map SLAM has moved past: a jump (the epoch), or a cell it resets that
    // SLAM wrote since (a phantom may stand there again): recomputed now, on a fresh copy.
    if (outcome->dropped || outcome->erase_conflicts > 0) {
      for (const std::uint32_t id : it->second.objects) {
        if (applied_.erase(id) > 0) recomputed_.fetch_add(1, std::memory_order_relaxed);
      }
    }
    in_flight_.erase(it);
  }
}

bool MapUpdater::changed(const ReflectiveObject& o) const {
  const auto it = applied_.find(o.id);
  return it == applied_.end() || it->second.kind != o.kind || it->second.a != o.a ||
         it->second.b != o.b;
}

void MapUpdater::submit_whole(const std::vector<Pending>& pending) {
  for (const Pending& p : pending) {
    MapEdit edit;
    edit.kind = MapEdit::Kind::ApplyObject;
    edit.update = p.update;
    if (!pipe_->submit_edit(edit)) continue;
    applied_[p.id] = p.as;
    submitted_.fetch_add(1, std::memory_order_relaxed);
  }
}

void MapUpdater::submit_live(const std::vector<Pending>& pending) {
  // The mirrors first: SLAM stops mapping what it sees in them while the update is computed.
  for (const Pending& p : pending) {
    if (p.update->object.kind != slam::ObjectKind::kMirror) continue;
    MapEdit known;
    known.kind = MapEdit::Kind::KnownMirror;
    known.a = p.update->object.a;
    known.b = p.update->object.b;
    pipe_->submit_edit(known);  // full queue: the delta brings the mirror too
  }
  const auto start = std::chrono::steady_clock::now();
  const std::shared_ptr<const MapCopy> copy = pipe_->copy_map();
  if (!copy) {  // finished meanwhile
    submit_whole(pending);
    return;
  }
  auto delta = std::make_shared<MapEdit::DeltaUpdate>();
  delta->id = next_delta_id_++;
  delta->revision = copy->revision;
  delta->epoch = copy->epoch;
  slam::TsdGrid edited = copy->grid;
  InFlight flight;
  for (const Pending& p : pending) {
    const slam::MapUpdateReport report =
        slam::apply_object_update(edited, p.update->object, p.update->observations,
                                  p.update->options, p.update->evidence());
    if (p.update->object.kind == slam::ObjectKind::kMirror)
      delta->mirrors.push_back(p.update->object);
    if (report.error.empty()) delta->surfaces.push_back(report.surface);
    flight.objects.push_back(p.id);
  }
  delta->objects = pending.size();
  delta->changes = slam::diff(copy->grid, edited);
  last_compute_ms_.store(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(),
      std::memory_order_relaxed);
  MapEdit edit;
  edit.kind = MapEdit::Kind::ApplyDelta;
  edit.delta = delta;
  if (!pipe_->submit_edit(edit)) return;  // full: the objects stay unapplied, tried next run
  for (const Pending& p : pending) applied_[p.id] = p.as;
  submitted_.fetch_add(pending.size(), std::memory_order_relaxed);
  deltas_.fetch_add(1, std::memory_order_relaxed);
  flight.delta = std::move(delta);
  in_flight_.emplace(flight.delta->id, std::move(flight));
}

MapUpdaterStats MapUpdater::stats() const {
  return {submitted_.load(std::memory_order_relaxed), recomputed_.load(std::memory_order_relaxed),
          deltas_.load(std::memory_order_relaxed),
          last_compute_ms_.load(std::memory_order_relaxed)};
}

}  // namespace refmap::pipeline::postfilter
