// Checkpoints a running pipeline at an interval and once more on shutdown.
//
// Its own thread: every interval_s it asks the SLAM stage for a copy of its state
// (Pipeline2d::request_state(), served after the scan the stage is on), waits a bounded time
// for that copy to be published, and writes it through a CheckpointStore. Nothing here is on
// the per-scan path, and the pipeline never waits for it: the only cost to the SLAM stage is
// the copy it makes when asked. A checkpoint is skipped when nothing changed since the last
// one (no scan processed, no map edit applied).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "daemon/persistence/checkpoint_store.hpp"
#include "pipeline/pipeline2d.hpp"

namespace refmap::persistence {

struct CheckpointOptions {
  std::string directory;         // the state directory (systemd: StateDirectory=refmap)
  double interval_s = 60.0;      // s between checkpoints while running; 0: only on shutdown.
                                 // 0, or 1 .. 86400
  bool resume = false;           // start from the checkpoint in `directory` when there is one
  double state_timeout_s = 5.0;  // s to wait for the SLAM stage's copy; 0.1 .. 600
  // Empty when valid; else one line naming the field, the value and the allowed range.
  std::string validate() const;
};

struct CheckpointerStats {
  std::uint64_t written = 0;
  std::uint64_t failures = 0;  // writes that failed (last_error says why)
  std::uint64_t skipped = 0;   // nothing changed since the last checkpoint
  std::uint64_t timeouts = 0;  // no state published in time (no scan arrived to publish it)
  std::uint64_t last_bytes = 0;
  double last_duration_ms = 0.0;
  std::int64_t last_unix_ns = 0;  // wall time of the last checkpoint written; 0: none yet
  std::uint64_t last_scans = 0;   // SlamState::scans of the last checkpoint written
  std::string last_error;         // empty when the last attempt succeeded
};

class Checkpointer {
 public:
  // Called on the checkpointer's thread for each checkpoint: must be thread-safe. Empty: the
  // objects are written as an empty array.
  using ObjectsProvider = std::function<nlohmann::json()>;

  // `extra_metadata` is merged into every checkpoint's metadata (e.g. mode, scene).
  Checkpointer(CheckpointOptions options, ObjectsProvider objects = {},
               nlohmann::json extra_metadata = nlohmann::json::object());
  ~Checkpointer();  // stop()
  Checkpointer(const Checkpointer&) = delete;
  Checkpointer& operator=(const Checkpointer&) = delete;

  // Starts the thread on `pipeline`, which must outlive stop(). Once only.
  void start(pipeline::Pipeline2d& pipeline);
  // A checkpoint as soon as possible (e.g. POST /api/v1/save), also with interval_s = 0.
  void request_now();
  // Ends the thread (waits for a write in progress). Idempotent.
  void stop();
  // After pipeline.finish(): stop(), then write final_state() unless nothing changed since
  // the last checkpoint. False if a write was needed and failed.
  bool final(const pipeline::Pipeline2d& pipeline);

  CheckpointerStats stats() const;
  CheckpointStore& store() { return store_; }
  const CheckpointOptions& options() const { return options_; }

 private:
  void run(pipeline::Pipeline2d& pipeline);
  void checkpoint_running(pipeline::Pipeline2d& pipeline);
  bool write(const pipeline::SlamState& state);
  static std::uint64_t change_key(const pipeline::Pipeline2d& pipeline);

  CheckpointOptions options_;
  CheckpointStore store_;
  ObjectsProvider objects_;
  nlohmann::json extra_metadata_;
  // Checkpointer thread only.
  std::uint64_t last_key_ = 0;  // change_key() when the last checkpoint was asked for
  bool pending_ = false;        // a state request not yet served
  std::uint64_t pending_key_ = 0;
  std::weak_ptr<const pipeline::SlamState> before_;  // state() when it was asked for

  std::mutex mutex_;  // wake-ups: stop_, requested_
  std::condition_variable wake_;
  bool stop_ = false;
  bool requested_ = false;
  std::thread thread_;

  mutable std::mutex stats_mutex_;
  CheckpointerStats stats_;
};

}  // namespace refmap::persistence
