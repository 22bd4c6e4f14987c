// The Post-Filter as a pipeline stage (issue 6): a thread of its own, fed by the SLAM stage
// through a ScanObserver and a bounded SPSC ring of pooled frames. It keeps the history
// (PostFilter2d::add), watches the poses for loop closures, and runs the filter chain on a
// trigger: a loop closure, request_run() (POST /api/v1/postfilter), or the end of the run. Each
// run publishes an immutable ObjectsSnapshot, swapped atomically, for the server and the
// outputs, and hands the classified objects to an optional callback (the map update).
//
// Lossless (replay): the SLAM thread waits for room in the ring, so every scan is stored and a
// replay gives the same objects. Live: a full ring drops the scan (counted); the SLAM thread
// never waits.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pipeline/buffer_pool.hpp"
#include "pipeline/channel.hpp"
#include "pipeline/loop_closure.hpp"
#include "pipeline/pipeline2d.hpp"
#include "pipeline/postfilter/postfilter2d.hpp"

namespace refmap::pipeline::postfilter {

struct ObjectsSnapshot {
  std::uint64_t version = 0;  // 1, 2, ... per run that changed the objects
  int runs = 0;               // filter-chain runs so far
  std::string trigger;        // what started the last run: loop_closure | request | end
  std::vector<ReflectiveObject> objects;
  // Mirrored (phantom) points behind mirrors, reflected across their mirror: where they truly
  // are, in the world frame (subsampled to at most kMaxBackprojected).
  std::vector<Eigen::Vector2f> backprojected;
  std::uint64_t history_scans = 0, history_bytes = 0;
  static constexpr std::size_t kMaxBackprojected = 20000;
};

struct PostFilterStageOptions {
  PostFilterOptions filter;
  LoopClosureOptions loop;
  bool loop_closure_trigger = true;
  bool lossless = false;          // true in replay (backpressure)
  std::size_t queue_capacity = 64;
};

struct PostFilterStageStats {
  std::uint64_t scans_stored = 0, scans_dropped = 0, loop_closures = 0, runs = 0;
  double last_run_ms = 0.0;
  // The history's memory now and its budget (postfilter.history_max_mb; 0: unbounded), and
  // what the budget compacted (ScanHistory::compact()).
  std::uint64_t history_bytes = 0, history_budget_bytes = 0;
  std::uint64_t history_compactions = 0, history_decimated_scans = 0, history_summarised_scans = 0;
};

class PostFilterStage : public ScanObserver {
 public:
  // Called on the stage's thread after each run with the new snapshot (e.g. to submit map
  // edits); may be empty.
  using OnRun = std::function<void(const ObjectsSnapshot&, const PostFilter2d&)>;

  explicit PostFilterStage(PostFilterStageOptions options, OnRun on_run = {});
  ~PostFilterStage() override;
  PostFilterStage(const PostFilterStage&) = delete;
  PostFilterStage& operator=(const PostFilterStage&) = delete;

  // SLAM thread.
  void on_scan(const MaskedScan& scan, const slam::ScanResult& result) override;

  // Any thread: run the filter chain once the scans queued so far are stored.
  void request_run();
  // Closes the input, stores what is queued, runs the chain once more if `run_at_end` (and the
  // history changed since the last run), joins. Idempotent.
  void finish(bool run_at_end);

  std::shared_ptr<const ObjectsSnapshot> objects() const { return snapshot_.load(); }
  PostFilterStageStats stats() const;
  // Any thread: the step of the run going on (issue 17: a long final run is logged).
  const RunProgress& progress() const { return progress_; }

 private:
  struct Frame {
    MaskedScan scan;
    slam::Pose2 pose;
  };
  void run_thread();
  void run_chain(const char* trigger);

  PostFilterStageOptions options_;
  OnRun on_run_;
  PostFilter2d filter_;
  LoopClosureDetector loop_;
  BufferPool<Frame> pool_;
  Channel<Frame*> ring_;
  std::atomic<bool> run_requested_{false}, finished_{false}, run_at_end_{false};
  std::atomic<std::shared_ptr<const ObjectsSnapshot>> snapshot_;
  std::atomic<std::uint64_t> stored_{0}, dropped_{0}, loops_{0}, runs_{0};
  std::atomic<double> last_run_ms_{0.0};
  RunProgress progress_;
  std::atomic<std::uint64_t> history_bytes_{0}, history_compactions_{0}, history_decimated_{0},
      history_summarised_{0};
  std::uint64_t stored_at_last_run_ = 0;
  std::uint64_t version_ = 0;
  std::thread thread_;
};

}  // namespace refmap::pipeline::postfilter
