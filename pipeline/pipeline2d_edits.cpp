// Pipeline2d's map edits (issue 6, issue 15): the edit and command queues, the live map
// updates written a slice per scan, and the map copy they are computed on. SLAM thread unless
// said otherwise.
#include <algorithm>
#include <chrono>
#include <limits>

#include "pipeline/pipeline2d.hpp"
#include "pipeline/stage_clock.hpp"
#include "slam/tsd_edit.hpp"

namespace refmap::pipeline {

std::shared_ptr<const MapCopy> Pipeline2d::copy_map() {
  const std::uint64_t served = copies_served_.load(std::memory_order_acquire);
  if (finished()) return nullptr;
  copy_requested_.store(true, std::memory_order_release);
  copies_served_.wait(served, std::memory_order_acquire);  // finish() wakes it too
  // Taken out of the slot, so that the grid is freed on this thread, not on the SLAM thread.
  return map_copy_.exchange(nullptr);
}

void Pipeline2d::serve_map_copy() {
  // Not while a delta is being applied or waits: a copy with half an update in it would see the
  // rest of that update as SLAM's writes (conflicts).
  if (!copy_requested_.load(std::memory_order_acquire) || delta_ || edits_.depth() > 0) return;
  copy_requested_.store(false, std::memory_order_relaxed);
  // One grid copy per update (not per scan): the price of never holding the map for the update.
  map_copy_.store(std::make_shared<const MapCopy>(
      MapCopy{resumed_scans_ + slammed_.load(std::memory_order_relaxed), epoch_, slam_->map()}));
  map_copies_.fetch_add(1, std::memory_order_relaxed);
  copies_served_.fetch_add(1, std::memory_order_release);
  copies_served_.notify_all();
}

bool Pipeline2d::submit_edit(const MapEdit& edit) {
  const std::size_t cells =
      edit.kind == MapEdit::Kind::ApplyDelta && edit.delta ? edit.delta->changes.size() : 0;
  cells_queued_.fetch_add(cells, std::memory_order_relaxed);
  if (edits_.push(edit)) return true;
  cells_queued_.fetch_sub(cells, std::memory_order_relaxed);
  return false;
}
bool Pipeline2d::submit_command(const MapEdit& edit) { return commands_.push(edit); }

void Pipeline2d::reassert_surfaces() {
  if (known_.surfaces() == 0) return;
  surfaces_forced_.fetch_add(known_.reassert(slam_->map()), std::memory_order_relaxed);
  slam_->invalidate_model();
}

void Pipeline2d::apply_edits() {
  if (!slam_) return;  // no map yet: edits wait for the first scan
  // Live, a delta takes at most the per-scan budget of cells; the edits behind it wait, in order.
  std::size_t budget = options_.update_cells_per_scan == 0 || finished()
                           ? std::numeric_limits<std::size_t>::max()
                           : options_.update_cells_per_scan;
  for (;;) {
    if (delta_) {
      if (budget == 0) break;
      budget -= continue_delta(budget);
      continue;
    }
    const auto edit = edits_.try_pop();
    if (!edit) break;
    if (edit->kind == MapEdit::Kind::ApplyDelta) {
      if (edit->delta) budget -= start_delta(edit->delta, budget);
    } else {
      apply_edit(*edit);
    }
  }
  while (const auto command = commands_.try_pop()) apply_edit(*command);
}

std::size_t Pipeline2d::start_delta(std::shared_ptr<const MapEdit::DeltaUpdate> delta,
                                    std::size_t budget) {
  cells_queued_.fetch_sub(delta->changes.size(), std::memory_order_relaxed);
  delta_ = std::move(delta);
  delta_next_ = 0;
  delta_outcome_ = UpdateOutcome{delta_->id, 0, 0, 0, false, 0};
  if (delta_->epoch != epoch_) {
    finish_delta(/*dropped=*/true);
    return 0;
  }
  for (const slam::ReflectiveObject& mirror : delta_->mirrors) known_.remember_mirror(mirror);
  return continue_delta(budget);
}

std::size_t Pipeline2d::continue_delta(std::size_t budget) {
  const auto start = std::chrono::steady_clock::now();
  const slam::SliceResult r = slam::apply_slice(slam_->map(), delta_->changes, delta_next_, budget);
  const std::size_t visited = r.next - delta_next_;
  delta_next_ = r.next;
  delta_outcome_.applied += r.applied;
  delta_outcome_.conflicts += r.conflicts;
  delta_outcome_.erase_conflicts += r.erase_conflicts;
  cells_applied_.fetch_add(r.applied, std::memory_order_relaxed);
  cells_conflicted_.fetch_add(r.conflicts, std::memory_order_relaxed);
  slices_.fetch_add(1, std::memory_order_relaxed);
  if (r.applied > 0) slam_->invalidate_model();
  slice_latency_.record(elapsed_us(start));
  cells_pending_.store(delta_->changes.size() - delta_next_, std::memory_order_relaxed);
  if (delta_next_ >= delta_->changes.size()) finish_delta(/*dropped=*/false);
  return visited;
}

void Pipeline2d::finish_delta(bool dropped) {
  delta_outcome_.dropped = dropped;
  delta_outcome_.scans_in_flight =
      resumed_scans_ + slammed_.load(std::memory_order_relaxed) - delta_->revision;
  if (dropped) {
    updates_dropped_.fetch_add(1, std::memory_order_relaxed);
  } else {
    // SLAM's writes since the copy win over the update's (conflicts), but not over the objects'
    // surfaces: what crossed their lines then was the reflection or the pane's invisibility.
    for (const slam::ForcedSurface& surface : delta_->surfaces) known_.remember_surface(surface);
    reassert_surfaces();
    updates_applied_.fetch_add(1, std::memory_order_relaxed);
    if (delta_outcome_.erase_conflicts > 0)
      updates_conflicted_.fetch_add(1, std::memory_order_relaxed);
    object_updates_.fetch_add(delta_->objects, std::memory_order_relaxed);
  }
  outcomes_.push(delta_outcome_);  // full: the submitter stopped reading (counted as refused)
  edits_applied_.fetch_add(1, std::memory_order_relaxed);
  // The submitter holds the delta until it reads the outcome: it is not freed here.
  delta_.reset();
  cells_pending_.store(0, std::memory_order_relaxed);
  record_map_size();
}

void Pipeline2d::apply_edit(const MapEdit& edit) {
  if (edit.kind == MapEdit::Kind::Reset) {
    // A command, not the per-scan path: a fresh map is allocated here.
    refused_before_reset_ += slam_->map().refused_cells();
    slam_ = std::make_unique<slam::TsdSlam2d>(options_.slam, beams_);
    have_previous_pose_ = false;
    motion_.reset();  // the pose jumps to the new origin: no motion
    known_.clear();  // in the old map's frame
    resets_.fetch_add(1, std::memory_order_relaxed);
    ++epoch_;
    if (delta_) finish_delta(/*dropped=*/true);  // it belongs to the old map
  } else if (edit.kind == MapEdit::Kind::ApplyObject) {
    if (edit.update) {
      const MapEdit::ObjectUpdate& u = *edit.update;
      const slam::MapUpdateReport report = slam::apply_object_update(
          slam_->map(), u.object, u.observations, u.options, u.evidence());
      if (u.object.kind == slam::ObjectKind::kMirror) known_.remember_mirror(u.object);
      if (report.error.empty()) known_.remember_surface(report.surface);
      // A mirror's true points are pushed along the reflected beams, which may cross another
      // object's line (a beam that met two mirrors): every known surface goes in again last.
      reassert_surfaces();
      object_updates_.fetch_add(1, std::memory_order_relaxed);
    }
  } else if (edit.kind == MapEdit::Kind::KnownMirror) {
    known_.remember_mirror({edit.a, edit.b, slam::ObjectKind::kMirror});
    edits_applied_.fetch_add(1, std::memory_order_relaxed);
    return;  // the map is unchanged
  } else if (edit.kind == MapEdit::Kind::ApplyDelta) {
    return;  // apply_edits() takes deltas
  } else if (edit.kind == MapEdit::Kind::ForceSurface) {
    slam::force_surface(slam_->map(), edit.a, edit.b, edit.side_normal);
  } else {
    const int n = std::clamp(edit.polygon_size, 0, MapEdit::kMaxPolygon);
    slam::clear_region(slam_->map(), std::span<const Eigen::Vector2f>(edit.polygon.data(),
                                                                      static_cast<std::size_t>(n)));
  }
  slam_->invalidate_model();
  edits_applied_.fetch_add(1, std::memory_order_relaxed);
  record_map_size();
}

}  // namespace refmap::pipeline
