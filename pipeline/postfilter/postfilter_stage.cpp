#include "pipeline/postfilter/postfilter_stage.hpp"

#include <chrono>

namespace refmap::pipeline::postfilter {

PostFilterStage::PostFilterStage(PostFilterStageOptions options, OnRun on_run)
    : options_(std::move(options)),
      on_run_(std::move(on_run)),
      filter_(options_.filter),
      loop_(options_.loop),
      pool_(options_.queue_capacity + 2),
      ring_(options_.queue_capacity) {
  snapshot_.store(std::make_shared<ObjectsSnapshot>());
  thread_ = std::thread([this] { run_thread(); });
}

PostFilterStage::~PostFilterStage() { finish(false); }

void PostFilterStage::on_scan(const MaskedScan& scan, const slam::ScanResult& result) {
  if (finished_.load(std::memory_order_acquire)) return;
  // The pool holds a full ring plus the frame being stored and a spare, so with push_wait
  // (lossless) acquire() cannot fail.
  Frame* frame = pool_.acquire();
  if (frame == nullptr) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
  } else {
    frame->scan = scan;
    frame->pose = result.pose;
    const bool queued = options_.lossless ? ring_.push_wait(frame) : ring_.push(frame);
    if (!queued) {
      pool_.release(frame);
      dropped_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  // A request from another thread rides behind this scan (the ring has one producer).
  if (run_requested_.exchange(false, std::memory_order_acq_rel)) {
    if (!(options_.lossless ? ring_.push_wait(nullptr) : ring_.push(nullptr))) {
      run_requested_.store(true, std::memory_order_release);  // try again with the next scan
    }
  }
}

void PostFilterStage::request_run() { run_requested_.store(true, std::memory_order_release); }

void PostFilterStage::finish(bool run_at_end) {
  if (finished_.exchange(true, std::memory_order_acq_rel)) return;
  run_at_end_.store(run_at_end, std::memory_order_release);
  ring_.close();
  if (thread_.joinable()) thread_.join();
}

void PostFilterStage::run_thread() {
  while (const auto next = ring_.pop_wait()) {
    Frame* frame = *next;
    if (frame == nullptr) {
      run_chain("request");
      continue;
    }
    if (filter_.add(frame->scan, frame->pose)) stored_.fetch_add(1, std::memory_order_relaxed);
    const HistoryMemory memory = filter_.history().memory();
    history_bytes_.store(memory.total_bytes(), std::memory_order_relaxed);
    history_compactions_.store(memory.compactions, std::memory_order_relaxed);
    history_decimated_.store(memory.decimated_scans, std::memory_order_relaxed);
    history_summarised_.store(memory.summarised_scans, std::memory_order_relaxed);
    const slam::Pose2 pose = frame->pose;
    pool_.release(frame);
    if (options_.loop_closure_trigger && loop_.add(pose)) {
      loops_.fetch_add(1, std::memory_order_relaxed);
      run_chain("loop_closure");
    }
  }
  if (!run_at_end_.load(std::memory_order_acquire)) return;
  if (runs_.load() == 0 || stored_.load() != stored_at_last_run_) {
    run_chain("end");
  } else if (on_run_) {
    // Nothing new to classify, but the map is final now: the last run's objects are handed over
    // again as the end's, so that updates applied live around SLAM's writes are redone whole.
    ObjectsSnapshot last = *snapshot_.load();
    last.trigger = "end";
    progress_.begin("handing the map update over", "objects", last.objects.size());
    on_run_(last, filter_);
    progress_.end();
  }
}

void PostFilterStage::run_chain(const char* trigger) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<ReflectiveObject>& objects = filter_.run(&progress_);
  stored_at_last_run_ = stored_.load(std::memory_order_relaxed);
  auto snap = std::make_shared<ObjectsSnapshot>();
  snap->runs = static_cast<int>(runs_.fetch_add(1, std::memory_order_relaxed) + 1);
  snap->trigger = trigger;
  snap->objects = objects;
  const auto previous = snapshot_.load();
  const auto same = [](const ReflectiveObject& x, const ReflectiveObject& y) {
    return x.id == y.id && x.kind == y.kind && x.a == y.a && x.b == y.b;
  };
  const bool changed = previous->objects.size() != objects.size() ||
                       !std::equal(objects.begin(), objects.end(), previous->objects.begin(), same);
  snap->version = changed ? ++version_ : version_;
  for (const ReflectiveObject& o : objects) {
    if (o.kind != ObjectKind::kMirror) continue;
    for (const BehindPoint& p : filter_.behind_points(o.id)) {
      if (snap->backprojected.size() >= ObjectsSnapshot::kMaxBackprojected) break;
      snap->backprojected.push_back(reflect_across(o.line, p.world));
    }
  }
  snap->history_scans = filter_.history().size();
  snap->history_bytes = filter_.history().memory().total_bytes();
  last_run_ms_.store(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  if (on_run_) {
    progress_.begin("handing the map update over", "objects", objects.size());
    on_run_(*snap, filter_);
    progress_.end();
  }
  snapshot_.store(std::move(snap));
}

PostFilterStageStats PostFilterStage::stats() const {
  PostFilterStageStats s;
  s.scans_stored = stored_.load(std::memory_order_relaxed);
  s.scans_dropped = dropped_.load(std::memory_order_relaxed);
  s.loop_closures = loops_.load(std::memory_order_relaxed);
  s.runs = runs_.load(std::memory_order_relaxed);
  s.history_bytes = history_bytes_.load(std::memory_order_relaxed);
  const double budget_mb = options_.filter.history_max_mb;
  s.history_budget_bytes = budget_mb > 0.0 ? static_cast<std::uint64_t>(budget_mb * 1024.0 * 1024.0) : 0;
  s.history_compactions = history_compactions_.load(std::memory_order_relaxed);
  s.history_decimated_scans = history_decimated_.load(std::memory_order_relaxed);
  s.history_summarised_scans = history_summarised_.load(std::memory_order_relaxed);
  s.last_run_ms = last_run_ms_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace refmap::pipeline::postfilter
