// The 3D stage's map thread (pipeline3d.hpp): inserts the filtered sweeps, keeps the 3D
// Post-Filter's history, runs it and applies its map update, and publishes the snapshots.
#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "pipeline/pipeline3d/pipeline3d_impl.hpp"

namespace refmap::pipeline {

using namespace stage3d;

bool stage3d::same_object(const Object3dInfo& a, const Object3dInfo& b) {
  const Eigen::Vector3f ca = 0.25f * (a.corners[0] + a.corners[1] + a.corners[2] + a.corners[3]);
  const Eigen::Vector3f cb = 0.25f * (b.corners[0] + b.corners[1] + b.corners[2] + b.corners[3]);
  return (ca - cb).norm() < 0.3f && std::abs(a.normal.dot(b.normal)) > 0.985f;
}

// A sweep from a viewpoint the history has still adds evidence when its Pre-Filter found a
// surface that neither the last run's objects nor an earlier such sweep account for: a mirror
// echoes only near perpendicular incidence, so one half turn may catch what the kept ones missed.
// Each such surface adds one sweep: the history stays bounded while the robot stands.
bool Pipeline3d::Impl::shows_unexplained_object(const FilteredSweep& f) {
  const postfilter3d::PostFilter3dOptions& pf = options.postfilter_options;
  const prefilter3d::MergeRule rule{pf.merge_angle_rad, pf.merge_offset_m, pf.merge_gap_m};
  // The Post-Filter's own merge rule: a surface that would merge into one of these is explained.
  const auto merges_into = [&](const prefilter3d::PlaneRect& r,
                               const std::vector<prefilter3d::PlaneRect>& planes) {
    return std::any_of(planes.begin(), planes.end(), [&](const prefilter3d::PlaneRect& p) {
      return prefilter3d::same_plane(r, p, rule) || prefilter3d::same_plane(p, r, rule);
    });
  };
  bool news = false;
  for (const prefilter3d::Object3d& o : f.result.objects) {
    if (merges_into(o.rect, run_planes) || merges_into(o.rect, evidence_planes)) continue;
    evidence_planes.push_back(o.rect);
    news = true;
  }
  return news;
}

void Pipeline3d::Impl::run_postfilter() {
  if (!use_postfilter || history.size() == 0) return;
  const auto start = std::chrono::steady_clock::now();
  classified = postfilter.run(history, &owner.postfilter_progress_);
  have_classified = true;
  const postfilter3d::MapUpdate3dStats u = postfilter3d::apply_map_update(
      classified, history, map, options.postfilter_options, &owner.postfilter_progress_);
  postfilter_latency.record(elapsed_us(start));
  postfilter_runs.fetch_add(1, std::memory_order_relaxed);
  postfilter_objects.store(classified.size(), std::memory_order_relaxed);
  mu_surface.store(u.surface_voxels, std::memory_order_relaxed);
  mu_cleared.store(u.cleared_voxels, std::memory_order_relaxed);
  mu_reflected.store(u.reflected_points, std::memory_order_relaxed);
  mu_glass.store(u.glass_points, std::memory_order_relaxed);
  mu_viewpoints.store(u.viewpoints, std::memory_order_relaxed);
  history_bytes.store(history.memory().total_bytes(), std::memory_order_relaxed);
  // A standing robot's sweeps are checked against these (shows_unexplained_object).
  run_planes.clear();
  for (const postfilter3d::Classified3d& o : classified) run_planes.push_back(o.rect);
  // The sweep thread marks the later sweeps' echoes through these mirrors (known_mirrors3d.hpp).
  known_mirrors.store(std::make_shared<const postfilter3d::KnownMirrors3d>(
      postfilter3d::KnownMirrors3d::of(classified, options.postfilter_options)));
}

void Pipeline3d::Impl::publish(bool final) {
  const auto start = std::chrono::steady_clock::now();
  auto snap = std::make_shared<Map3dSnapshot>();
  snap->version = ++versions;
  snap->sweeps = sweeps_done.load(std::memory_order_relaxed);
  snap->sweep_index = last_index;
  snap->sweep_origin = last_origin;
  snap->sweep_end_ns = last_end_ns;
  snap->cloud = last_cloud;
  if (have_classified) {
    for (const postfilter3d::Classified3d& o : classified) snap->objects.push_back(info_of(o));
  } else {
    snap->objects = live_objects;
  }
  snap->resolution_m = options.map.resolution_m;
  snap->postfilter_runs = postfilter_runs.load(std::memory_order_relaxed);
  snap->final = final;
  // The costly parts only when asked for (a request waits for this publication) or at the end.
  const unsigned wanted =
      final ? kMap3dAllParts : owner.map_parts_requested_.exchange(0, std::memory_order_acq_rel);
  if (wanted & kMap3dBinary) {
    last_binary = {std::make_shared<const std::string>(map.to_bt()), snap->version};
    binary_encodings.fetch_add(1, std::memory_order_relaxed);
  }
  if (wanted & kMap3dOccupied) {
    last_occupied = {std::make_shared<const std::vector<Eigen::Vector3f>>(map.occupied_centres()),
                     snap->version};
    last_memory_bytes =
        map.memory_bytes();  // a walk of the whole tree in OctoMap: with the centres
    occupied_encodings.fetch_add(1, std::memory_order_relaxed);
    map_bytes.store(last_memory_bytes, std::memory_order_relaxed);
  }
  snap->octomap_bt = last_binary;
  snap->occupied = last_occupied;
  snap->memory_bytes = last_memory_bytes;
  std::shared_ptr<const Map3dSnapshot> published = std::move(snap);
  publish_latency.record(elapsed_us(start));
  owner.snapshot_.store(published);
  if (listener) listener(published);
}

// Stores the sweep in the Post-Filter's history if it adds a viewpoint or evidence, feeds the
// Loop-Closure trigger, and says whether a run is due (live: a loop closed, the robot stopped,
// or a new surface; replay runs at finish() only).
bool Pipeline3d::Impl::add_to_history(const FilteredSweep& f) {
  bool run = false;
  const KeySweeps::Decision key = key_sweeps.add(f.index, f.origin);
  const bool news = !key.keep && shows_unexplained_object(f);
  if (key.keep) evidence_planes.clear();  // a new viewpoint: the robot moved on
  if (key.keep || news) {
    history.add(f.sweep, f.result, f.line_origins);
    history_bytes.store(history.memory().total_bytes(), std::memory_order_relaxed);
  } else {
    sweeps_not_kept.fetch_add(1, std::memory_order_relaxed);
  }
  if (loop.add(f.origin)) {
    loop_closures.fetch_add(1, std::memory_order_relaxed);
    run = live;  // replay: at finish() only, so a run does not depend on timing
  }
  // The robot stopped: all it will see from here is in the history (key_sweeps.hpp).
  if (key.stopped && live) {
    stop_runs.fetch_add(1, std::memory_order_relaxed);
    run = true;
  }
  if (news) {
    evidence_sweeps.fetch_add(1, std::memory_order_relaxed);
    run = run || live;
  }
  return run;
}

void Pipeline3d::Impl::run_map() {
  auto take = [&]() -> std::optional<FilteredSweep*> {
    if (live) {
      return sweeps.pop_newest(options.sweep_queue_capacity - 1,
                               [&](FilteredSweep* stale) { sweep_pool.release(stale); });
    }
    return sweeps.pop_wait();
  };
  while (const auto next = take()) {
    FilteredSweep* f = *next;
    const BusyMark busy(map_busy_since);
    const auto start = std::chrono::steady_clock::now();
    map.insert_sweep(f->mapping, f->origin);
    insertion_latency.record(elapsed_us(start));
    last_cloud = f->cloud;
    last_index = f->index;
    last_origin = f->origin;
    last_end_ns = f->end_ns;
    for (const Object3dInfo& o : f->objects) {
      auto same = std::find_if(live_objects.begin(), live_objects.end(),
                               [&](const Object3dInfo& k) { return same_object(k, o); });
      if (same == live_objects.end()) {
        live_objects.push_back(o);
        live_objects.back().id = static_cast<int>(live_objects.size()) - 1;
      } else {
        const int id = same->id;
        const std::uint64_t seen = same->sweeps_seen + 1;
        *same = o;
        same->id = id;
        same->sweeps_seen = seen;
      }
    }
    bool run = f->for_history && add_to_history(*f);
    sweep_pool.release(f);
    const std::uint64_t done = sweeps_done.fetch_add(1, std::memory_order_relaxed) + 1;
    // Backpressure: a request is left set; the run in finish() answers it.
    if (live && owner.postfilter_requested_.exchange(false, std::memory_order_acq_rel)) run = true;
    if (run) run_postfilter();
    if (options.snapshot_every_sweeps > 0 &&
        done % static_cast<std::uint64_t>(options.snapshot_every_sweeps) == 0) {
      publish();
    }
  }
  const BusyMark busy(map_busy_since);
  owner.postfilter_requested_.store(false, std::memory_order_relaxed);
  run_postfilter();  // the final run (also what a replay's requests waited for)
  if (sweeps_done.load(std::memory_order_relaxed) > 0 || versions == 0) publish(/*final=*/true);
}

}  // namespace refmap::pipeline
