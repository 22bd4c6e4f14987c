// The running daemon: one source (scanner, replay or refmap-sim), the 2D pipeline, the live
// map server, checkpoints and recordings, and the service manager's notifications, wired
// together from a Config. refmapd's main() parses the command line and calls run().
//
// Threads: the source's (driver), the pipeline's stages, the server's, the watchdog's, the
// checkpointer's, and the main thread, which supervises (stop, reload, scan rate, duration).
// The server reads this object through ApiBackend: atomics and published snapshots only.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/api_backend.hpp"
#include "daemon/config.hpp"
#include "daemon/live_feed.hpp"
#include "daemon/stop_signal.hpp"

namespace refmap::daemon {

struct ServiceParts;  // daemon/service_parts.hpp

// What the command line adds to the configuration.
struct RunOptions {
  // For SIGHUP: the file and --set assignments the configuration came from.
  std::optional<std::filesystem::path> config_file;
  std::vector<std::string> assignments;
  std::function<void(Config&)> apply_flags;  // the dedicated flags, re-applied on reload
  std::filesystem::path output_dir;  // map, trajectory and run.json at the end; empty: none
  double duration_s = 0.0;           // 0: until the source ends or a signal
  bool stop_on_disconnect = false;   // scanner: end the run when the peer closes
  bool keep_serving = false;         // after the source ends, serve until a signal
  std::filesystem::path record_mcap;  // issue 17: the Foxglove channels into this MCAP file
  std::string flags_summary;         // for run.json: how refmapd was started
};

class Service final : public ApiBackend {
 public:
  Service(Config config, RunOptions run);
  ~Service() override;
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Starts everything, waits for the end, shuts down in order; returns the exit code. Errors
  // at start-up (no scene, port in use, damaged configuration) are logged and give 1.
  int run(StopSignal& signals);

  // ApiBackend (the server thread).
  nlohmann::json status() const override;
  std::shared_ptr<const pipeline::MapSnapshot> map() const override;
  nlohmann::json objects() const override;
  std::uint64_t objects_version() const override;
  std::string metrics() const override;
  bool map3d_enabled() const override;
  std::shared_ptr<const pipeline::Map3dSnapshot> map3d() const override;
  void request_map3d(unsigned parts) override;
  CommandReply command(std::string_view name, const nlohmann::json& body) override;

 private:
  // The server (with http.enabled) and the MCAP recording it feeds (--record-mcap); false when
  // either cannot start (logged).
  bool start_server();
  // The main thread until a stop, the duration or (without --keep-serving) the source's end:
  // readiness, reloads, the scan rate, the replay's progress. Sets `reason`; the exit code of
  // a run finished meanwhile (--keep-serving), else 0.
  int supervise(StopSignal& signals, const pipeline::Pipeline2dOptions& options,
                std::string& reason);
  // The end of the run (service_finish.cpp); the exit code.
  int finish_run(const std::string& reason, const pipeline::Pipeline2dOptions& options);
  void reload();
  void sample_rate();
  std::string status_line() const;
  // The objects document (2D Post-Filter and, with 3D, "objects3d"), with at most max_points
  // back-projected points.
  nlohmann::json objects_document(std::size_t max_points) const;

  Config config_;  // the main thread's
  // What the other threads (server, watchdog) read: an immutable copy, swapped on reload.
  std::atomic<std::shared_ptr<const Config>> published_;
  RunOptions run_;
  std::chrono::steady_clock::time_point started_;
  std::unique_ptr<ServiceParts> parts_;  // everything that exists while running
  std::atomic<bool> running_{false};
  std::atomic<double> scan_rate_hz_{0.0};
  std::uint64_t rate_scans_ = 0;
  std::chrono::steady_clock::time_point rate_time_;
  std::atomic<std::uint64_t> reloads_{0};
  bool outputs_failed_ = false;  // main thread
};

// refmapd's exit status when the run's outputs could not be written (the previous ones stay).
inline constexpr int kExitOutputsFailed = 3;

}  // namespace refmap::daemon
