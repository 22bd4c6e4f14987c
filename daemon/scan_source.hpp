// Where refmapd's scans come from: a live scanner, a capture being replayed, or refmap-sim
// spawned by refmapd (mode sim). Each runs on the thread that calls run() and feeds a ScanSink
// (the pipeline); status() and counters are readable from any thread.
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "daemon/sim_process.hpp"
#include "drivers/scip/client.hpp"
#include "drivers/scip/replay_source.hpp"

namespace refmap::daemon {

// What the status and the metrics report of a source; every field is read atomically.
struct SourceCounters {
  std::uint64_t scans = 0, bytes = 0, check_errors = 0, resyncs = 0, skipped_blocks = 0, parse_errors = 0,
                reconnects = 0, stalls = 0, connect_failures = 0, handshake_failures = 0,
                dropped_scans = 0, rejected_scans = 0, error_status = 0;
  bool time_synchronised = false;
  double clock_offset_ms = 0.0, drift_ppm = 0.0;
};

// Before a replay starts: the file exists, is a regular file and yields at least one decodable
// scan (a file of random bytes or a text file would replay 0 scans). One line, or empty.
std::string check_replay_input(const std::filesystem::path& file);

class ScanSource {
 public:
  virtual ~ScanSource() = default;
  // Blocks until the source ends (end of a replay, --stop-on-disconnect) or stop().
  virtual void run() = 0;
  virtual void stop() = 0;  // any thread
  virtual std::string input() const = 0;  // "HOST:PORT" or the capture's path
  // "streaming", "connecting", "disconnected", "handshaking", "replaying", "ended", "stopped".
  virtual std::string link() const = 0;
  virtual SourceCounters counters() const = 0;
};

class ScannerSource : public ScanSource {
 public:
  ScannerSource(scip::ClientOptions options, scip::ScanSink& sink, scip::WireTap* tap = nullptr);
  void run() override { client_.run(); }
  void stop() override { client_.stop(); }
  std::string input() const override { return input_; }
  std::string link() const override;
  SourceCounters counters() const override;

 private:
  std::string input_;
  scip::Client client_;
};

// Counts the scans passing to the pipeline (a replay has no client counters).
class CountingSink : public scip::ScanSink {
 public:
  explicit CountingSink(scip::ScanSink& next) : next_(next) {}
  void on_scan(const scip::TimedScan& scan) override {
    scans_.fetch_add(1, std::memory_order_relaxed);
    next_.on_scan(scan);
  }
  void on_link(scip::LinkState state) override { next_.on_link(state); }
  void on_device(const scip::DeviceInfo& device) override { next_.on_device(device); }
  std::uint64_t scans() const { return scans_.load(std::memory_order_relaxed); }

 private:
  scip::ScanSink& next_;
  std::atomic<std::uint64_t> scans_{0};
};

class ReplayScanSource : public ScanSource {
 public:
  ReplayScanSource(std::filesystem::path file, scip::ReplayOptions options, scip::ScanSink& sink);
  void run() override;
  void stop() override { replay_.stop(); }
  std::string input() const override { return file_.string(); }
  std::string link() const override;
  SourceCounters counters() const override;
  // After run(): how the replay ended.
  const scip::ReplayReport& report() const { return report_; }
  // Any thread: how far the replay is (the progress line): bytes of this pass, scans delivered.
  std::uint64_t bytes_read() const { return replay_.bytes_read(); }
  std::uint64_t scans() const { return counting_.scans(); }

 private:
  std::filesystem::path file_;
  CountingSink counting_;
  scip::ReplaySource replay_;
  scip::ReplayReport report_;
  std::atomic<bool> running_{false}, ended_{false};
  std::atomic<std::uint64_t> parse_errors_{0};
};

// refmap-sim as a child process, streamed from over loopback like a real scanner.
class SimSource : public ScanSource {
 public:
  SimSource(const SimLaunch& launch, scip::ClientOptions options, scip::ScanSink& sink,
            scip::WireTap* tap = nullptr);
  void run() override { scanner_->run(); }
  void stop() override { scanner_->stop(); }
  std::string input() const override { return scanner_->input(); }
  std::string link() const override { return scanner_->link(); }
  SourceCounters counters() const override { return scanner_->counters(); }
  const std::filesystem::path& scene() const { return scene_; }

 private:
  std::filesystem::path scene_;
  SimProcess process_;
  std::unique_ptr<ScannerSource> scanner_;
};

}  // namespace refmap::daemon
